// The Eigen-free dense kernels of small_dense.cpp, included inside an anonymous namespace by
// small_dense.cpp (baseline instruction set) and small_dense_avx.cpp (-mavx, no FMA). Internal
// linkage and only compiler builtins here, so the two builds never share a symbol (see
// ipm_lanes.inc). Loops are axpys without reductions, so the AVX build vectorises them 4-wide and
// rounds every element exactly as the baseline build does: the results are bitwise the same.

// NC > 0: the size, known at compile time (loops unrolled / vectorised for it); NC == 0: runtime n.
template <int NC>
constexpr int dim(int n) {
  return NC > 0 ? NC : n;
}

// Right-looking Cholesky in place on the lower triangle of a (col-major, n x n).
template <int NC>
inline bool choleskyInPlace(double* a, int n_) {
  const int n = dim<NC>(n_);
  for (int k = 0; k < n; ++k) {
    double* ck = a + static_cast<std::ptrdiff_t>(k) * n;
    const double d = ck[k];
    if (!(d > 0.0)) return false;  // also NaN
    const double s = __builtin_sqrt(d);
    ck[k] = s;
    const double inv = 1.0 / s;
    for (int i = k + 1; i < n; ++i) ck[i] *= inv;
    for (int j = k + 1; j < n; ++j) {
      double* cj = a + static_cast<std::ptrdiff_t>(j) * n;
      const double ljk = ck[j];
      for (int i = j; i < n; ++i) cj[i] -= ck[i] * ljk;
    }
  }
  return true;
}

// Left-looking (column by column, the column accumulated in registers) for compile-time sizes:
// column j = A(:, j) - sum_{k<j} L(:, k) L(j, k) over the full column (rows above j are not
// used), which vectorises without remainders; the right-looking form updates the trailing
// matrix in memory after each column.
template <int NC>
inline bool choleskyFixed(const double* __restrict A, double* __restrict L) {
  constexpr int n = NC;
  for (int j = 0; j < n; ++j) {
    double acc[n];
    const double* aj = A + j * n;
    for (int r = 0; r < n; ++r) acc[r] = aj[r];
    for (int k = 0; k < j; ++k) {
      const double* lk = L + k * n;
      const double l = lk[j];
      for (int r = 0; r < n; ++r) acc[r] -= lk[r] * l;
    }
    const double d = acc[j];
    if (!(d > 0.0)) return false;  // also NaN
    const double s = __builtin_sqrt(d), inv = 1.0 / s;
    double* lj = L + j * n;
    for (int r = 0; r < n; ++r) lj[r] = r < j ? 0.0 : acc[r] * inv;
    lj[j] = s;
  }
  return true;
}

// Runtime size (the Schur complement, m ~ 50-70, and blocks above kMaxFixed): left-looking as
// well, the column accumulated in a stack buffer up to kMaxBuffered rows (measured at n = 54:
// 13.7k cycles against Eigen's LLT 22k), right-looking in place beyond.
constexpr int kMaxBuffered = 256;
// Four columns at a time: each earlier column's entries are loaded once for the four (a column's
// update from the earlier columns was load-bound). Per element the same operations in the same
// order as one column at a time (k ascending, then the block's own earlier columns).
inline bool choleskyLeftLooking(const double* __restrict A, double* __restrict L, int n) {
  double acc[4][kMaxBuffered];
  int j = 0;
  for (; j + 4 <= n; j += 4) {
    for (int c = 0; c < 4; ++c) {
      const double* aj = A + static_cast<std::ptrdiff_t>(j + c) * n;
      for (int r = j; r < n; ++r) acc[c][r] = aj[r];
    }
    for (int k = 0; k < j; ++k) {
      const double* lk = L + static_cast<std::ptrdiff_t>(k) * n;
      const double l0 = lk[j], l1 = lk[j + 1], l2 = lk[j + 2], l3 = lk[j + 3];
      for (int r = j; r < n; ++r) {
        const double x = lk[r];
        acc[0][r] -= x * l0;
        acc[1][r] -= x * l1;
        acc[2][r] -= x * l2;
        acc[3][r] -= x * l3;
      }
    }
    for (int c = 0; c < 4; ++c) {
      const int jc = j + c;
      for (int k = j; k < jc; ++k) {  // the block's own earlier columns, already final in L
        const double* lk = L + static_cast<std::ptrdiff_t>(k) * n;
        const double l = lk[jc];
        for (int r = jc; r < n; ++r) acc[c][r] -= lk[r] * l;
      }
      const double d = acc[c][jc];
      if (!(d > 0.0)) return false;  // also NaN
      const double s = __builtin_sqrt(d), inv = 1.0 / s;
      double* lj = L + static_cast<std::ptrdiff_t>(jc) * n;
      for (int r = 0; r < jc; ++r) lj[r] = 0.0;
      lj[jc] = s;
      for (int r = jc + 1; r < n; ++r) lj[r] = acc[c][r] * inv;
    }
  }
  for (; j < n; ++j) {
    double* a0 = acc[0];
    const double* aj = A + static_cast<std::ptrdiff_t>(j) * n;
    for (int r = j; r < n; ++r) a0[r] = aj[r];
    for (int k = 0; k < j; ++k) {
      const double* lk = L + static_cast<std::ptrdiff_t>(k) * n;
      const double l = lk[j];
      for (int r = j; r < n; ++r) a0[r] -= lk[r] * l;
    }
    const double d = a0[j];
    if (!(d > 0.0)) return false;  // also NaN
    const double s = __builtin_sqrt(d), inv = 1.0 / s;
    double* lj = L + static_cast<std::ptrdiff_t>(j) * n;
    for (int r = 0; r < j; ++r) lj[r] = 0.0;
    lj[j] = s;
    for (int r = j + 1; r < n; ++r) lj[r] = a0[r] * inv;
  }
  return true;
}

template <int NC>
bool cholesky(const double* A, double* L, double* U, int n_) {
  const int n = dim<NC>(n_);
  if constexpr (NC > 0) {
    if (!choleskyFixed<NC>(A, L)) return false;
  } else if (n <= kMaxBuffered) {
    if (!choleskyLeftLooking(A, L, n)) return false;
  } else {
    for (int j = 0; j < n; ++j)
      for (int i = 0; i < n; ++i) L[i + j * n] = i >= j ? A[i + j * n] : 0.0;
    if (!choleskyInPlace<NC>(L, n)) return false;
  }
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) U[i + j * n] = L[j + i * n];
  return true;
}

template <int NC>
bool positiveDefinite(const double* __restrict A, const double* __restrict B, double t, double* __restrict w, int n_) {
  const int n = dim<NC>(n_);
  if constexpr (NC > 0) {
    double S[NC * NC];
    for (int i = 0; i < n * n; ++i) S[i] = A[i] + t * B[i];
    return choleskyFixed<NC>(S, w);
  } else {
    for (int j = 0; j < n; ++j)
      for (int i = j; i < n; ++i) w[i + j * n] = A[i + j * n] + t * B[i + j * n];
    return choleskyInPlace<NC>(w, n);
  }
}

// T <- T L'^-1, i.e. V with V L' = T: V(:, j) = (T(:, j) - sum_{k<j} V(:, k) L(j, k)) / L(j, j),
// done as axpys of whole columns (length n, independent of each other: no dependency chain
// inside the inner loop, unlike column-by-column substitution).
template <int NC>
inline void rightSolveLtImpl(const double* __restrict L, double* __restrict T, int n_) {
  const int n = dim<NC>(n_);
  for (int j = 0; j < n; ++j) {
    const double* lj = L + static_cast<std::ptrdiff_t>(j) * n;
    double* vj = T + static_cast<std::ptrdiff_t>(j) * n;
    const double inv = 1.0 / lj[j];
    for (int r = 0; r < n; ++r) vj[r] *= inv;
    for (int i = j + 1; i < n; ++i) {
      double* ti = T + static_cast<std::ptrdiff_t>(i) * n;
      const double lij = lj[i];
      for (int r = 0; r < n; ++r) ti[r] -= vj[r] * lij;
    }
  }
}

// T <- T L^-1, i.e. W with W L = T: backwards, W(:, k) = T(:, k) / L(k, k), then
// T(:, i) -= W(:, k) L(k, i) = W(:, k) U(i, k) for i < k.
template <int NC>
inline void rightSolveLImpl(const double* __restrict U, double* __restrict T, int n_) {
  const int n = dim<NC>(n_);
  for (int k = n - 1; k >= 0; --k) {
    const double* uk = U + static_cast<std::ptrdiff_t>(k) * n;
    double* wk = T + static_cast<std::ptrdiff_t>(k) * n;
    const double inv = 1.0 / uk[k];
    for (int r = 0; r < n; ++r) wk[r] *= inv;
    for (int i = 0; i < k; ++i) {
      double* ti = T + static_cast<std::ptrdiff_t>(i) * n;
      const double uik = uk[i];
      for (int r = 0; r < n; ++r) ti[r] -= wk[r] * uik;
    }
  }
}

// Left-looking forms for compile-time sizes: each result column is accumulated in a local
// array (registers) over the earlier columns instead of updating the later columns in memory
// after each one (measured at n = 10: 850 -> ~500 cycles for T (L L')^-1).
// V L' = T:  V(:, j) = (T(:, j) - sum_{k<j} V(:, k) L(j, k)) / L(j, j),  L(j, k) = U(k, j).
template <int NC>
inline void rightSolveLtFixed(const double* __restrict U, double* __restrict T) {
  constexpr int n = NC;
  for (int j = 0; j < n; ++j) {
    const double* uj = U + j * n;
    double acc[n];
    double* tj = T + j * n;
    for (int r = 0; r < n; ++r) acc[r] = tj[r];
    for (int k = 0; k < j; ++k) {
      const double* vk = T + k * n;
      const double l = uj[k];
      for (int r = 0; r < n; ++r) acc[r] -= vk[r] * l;
    }
    const double inv = 1.0 / uj[j];
    for (int r = 0; r < n; ++r) tj[r] = acc[r] * inv;
  }
}
// W L = T:  W(:, k) = (T(:, k) - sum_{i>k} W(:, i) L(i, k)) / L(k, k), backwards.
template <int NC>
inline void rightSolveLFixed(const double* __restrict L, double* __restrict T) {
  constexpr int n = NC;
  for (int k = n - 1; k >= 0; --k) {
    const double* lk = L + k * n;
    double acc[n];
    double* tk = T + k * n;
    for (int r = 0; r < n; ++r) acc[r] = tk[r];
    for (int i = k + 1; i < n; ++i) {
      const double* wi = T + i * n;
      const double l = lk[i];
      for (int r = 0; r < n; ++r) acc[r] -= wi[r] * l;
    }
    const double inv = 1.0 / lk[k];
    for (int r = 0; r < n; ++r) tk[r] = acc[r] * inv;
  }
}

template <int NC>
void rightSolveLt(const double* L, const double* U, double* T, int n) {
  if constexpr (NC > 0) {
    (void)L;
    rightSolveLtFixed<NC>(U, T);
  } else {
    (void)U;
    rightSolveLtImpl<0>(L, T, n);
  }
}

template <int NC>
void rightSolve(const double* L, const double* U, double* T, int n) {
  if constexpr (NC > 0) {
    rightSolveLtFixed<NC>(U, T);
    rightSolveLFixed<NC>(L, T);
  } else {
    rightSolveLtImpl<0>(L, T, n);
    rightSolveLImpl<0>(U, T, n);
  }
}

// C(:, j) = sum_k A(:, k) B(k, j): axpys down A's columns.
template <int NC, bool kAdd>
void multiply(const double* __restrict A, const double* __restrict B, double* __restrict C, int n_) {
  const int n = dim<NC>(n_);
  for (int j = 0; j < n; ++j) {
    double* c = C + static_cast<std::ptrdiff_t>(j) * n;
    const double* b = B + static_cast<std::ptrdiff_t>(j) * n;
    if (!kAdd)
      for (int i = 0; i < n; ++i) c[i] = 0.0;
    for (int k = 0; k < n; ++k) {
      const double* a = A + static_cast<std::ptrdiff_t>(k) * n;
      const double bk = b[k];
      for (int i = 0; i < n; ++i) c[i] += a[i] * bk;
    }
  }
}

// Forward with L's columns, backward with U's (both contiguous axpys).
inline void solveVectorImpl(const double* __restrict L, const double* __restrict U, double* __restrict x, int n) {
  for (int k = 0; k < n; ++k) {
    const double* lk = L + static_cast<std::ptrdiff_t>(k) * n;
    const double xk = x[k] / lk[k];
    x[k] = xk;
    for (int i = k + 1; i < n; ++i) x[i] -= lk[i] * xk;
  }
  for (int k = n - 1; k >= 0; --k) {
    const double* uk = U + static_cast<std::ptrdiff_t>(k) * n;
    const double xk = x[k] / uk[k];
    x[k] = xk;
    for (int i = 0; i < k; ++i) x[i] -= uk[i] * xk;
  }
}

// Smallest eigenvalue of the symmetric tridiagonal (a, b) as a lower bound (the step stays inside
// the cone) to 1e-7 relative: the step is -1 / lambda_min, so the tolerance is relative to
// lambda_min itself, not to the spectral radius (a block whose largest eigenvalue is 1e3 x
// |lambda_min| would otherwise get a step short by up to 1 %, which undoes the 0.99 step
// fraction). `floor` (< 0) if no eigenvalue is below it (all those give the same capped step).
// Multisection on Sturm counts: each pass counts the eigenvalues below 8 points of the bracket at
// once, as two vectors of 4 (independent recurrences: their division chains overlap, where
// bisection waits for one chain per halving), narrowing the bracket 9 times per pass.
typedef double SdV4 __attribute__((vector_size(32)));
typedef long SdM4 __attribute__((vector_size(32)));
inline double tridiagonalMinEigenvalue(const double* a, const double* b, int n, double floor) {
  double lo = __builtin_inf(), hi = -lo;
  for (int i = 0; i < n; ++i) {
    const double r = (i > 0 ? __builtin_fabs(b[i - 1]) : 0.0) + (i < n - 1 ? __builtin_fabs(b[i]) : 0.0);
    lo = lo < a[i] - r ? lo : a[i] - r;
    hi = hi > a[i] + r ? hi : a[i] + r;
  }
  // the number of eigenvalues below each point (the negative LDL' pivots of T - x I), per lane
  const SdV4 tiny = {1e-300, 1e-300, 1e-300, 1e-300}, one = {1.0, 1.0, 1.0, 1.0};
  SdV4 c0, c1;
  auto countBelow = [&](SdV4 x0, SdV4 x1) __attribute__((always_inline)) {
    SdV4 q0 = a[0] - x0, q1 = a[0] - x1;
    c0 = (SdV4)((SdM4)one & (q0 < 0.0));
    c1 = (SdV4)((SdM4)one & (q1 < 0.0));
    for (int i = 1; i < n; ++i) {
      const double bb = b[i - 1] * b[i - 1];
      const SdM4 z0 = q0 == 0.0, z1 = q1 == 0.0;
      q0 = (SdV4)(((SdM4)q0 & ~z0) | ((SdM4)tiny & z0));
      q1 = (SdV4)(((SdM4)q1 & ~z1) | ((SdM4)tiny & z1));
      q0 = (a[i] - x0) - bb / q0;
      q1 = (a[i] - x1) - bb / q1;
      c0 += (SdV4)((SdM4)one & (q0 < 0.0));
      c1 += (SdV4)((SdM4)one & (q1 < 0.0));
    }
  };
  if (floor > lo) {
    const SdV4 f = {floor, floor, floor, floor};
    countBelow(f, f);
    if (c0[0] == 0.0) return floor;
  }
  hi = hi < floor ? hi : floor;
  // hi <= floor < 0: lo has no eigenvalue below it, hi at least one. From finite bounds ~25 passes
  // at most reach the tolerance; the cap ends the loop on non-finite data (lo = -inf from an
  // overflowed dX), which the IPM then rejects (dx finite).
  for (int it = 0; it < 70 && hi - lo > 1e-7 * __builtin_fabs(hi); ++it) {
    const double h = (hi - lo) * (1.0 / 9.0);
    SdV4 x0, x1;
    for (int p = 0; p < 4; ++p) {
      x0[p] = lo + (p + 1) * h;
      x1[p] = lo + (p + 5) * h;
    }
    countBelow(x0, x1);
    double nlo = lo, nhi = hi;
    for (int p = 0; p < 8; ++p) {
      if ((p < 4 ? c0[p] : c1[p - 4]) >= 1.0) {
        nhi = p < 4 ? x0[p] : x1[p - 4];
        break;
      }
      nlo = p < 4 ? x0[p] : x1[p - 4];
    }
    if (!(nhi - nlo < hi - lo)) break;  // no progress (non-finite bracket or exhausted precision)
    lo = nlo;
    hi = nhi;
  }
  return lo;
}

// The tridiagonal form (d, e) of the symmetric M (n x n, col-major, both triangles) by
// Householder reflections, column by column: with x = M(k+1:, k), v = x - alpha e_1 (alpha =
// -sign(x_1) |x|), tau = 2 / v'v, the trailing block becomes A - v w' - w v' with p = tau A v and
// w = p - (tau / 2)(p'v) v. The eigenvalues do not depend on the reflections' signs. Worked on a
// copy whose columns are padded to a multiple of 4 rows (zeros, which stay zero: v and w are zero
// there), as vectors of 4 (GCC's generic vectors: element-wise operations, so the baseline and AVX
// builds round alike); the two dot products per column are summed in the 4 lanes and combined in a
// fixed order (one chain of dependent additions made the loop latency-bound).
template <int NC>
inline void tridiagonalize(const double* __restrict M_, double* __restrict d, double* __restrict e) {
  constexpr int n = NC, nq = (NC + 3) / 4;  // vectors per padded column
  SdV4 M[nq * n];
  double* Ms = reinterpret_cast<double*>(M);  // element (i, j) at Ms[j * 4 nq + i]
  constexpr int ld = 4 * nq;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < ld; ++i) Ms[j * ld + i] = i < n ? M_[j * n + i] : 0.0;
  const SdV4 lane = {0.0, 1.0, 2.0, 3.0};
  for (int k = 0; k + 2 < n; ++k) {
    const SdV4* mk = M + k * nq;
    d[k] = Ms[k * ld + k];
    const double x0 = Ms[k * ld + k + 1];
    // v = M(:, k) below row k + 1 (then v(k + 1) = x0 - alpha)
    SdV4 v[nq], p[nq], w[nq];
    double* vs = reinterpret_cast<double*>(v);
    const double* ws = reinterpret_cast<const double*>(w);
    SdV4 acc = {};
    for (int q = 0; q < nq; ++q) {
      const SdM4 keep = (lane + 4.0 * q) > double(k + 1);
      v[q] = (SdV4)((SdM4)mk[q] & keep);
      acc += v[q] * v[q];
    }
    const double sigma = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    if (sigma == 0.0) {  // already tridiagonal in this column
      e[k] = x0;
      continue;
    }
    const double norm = __builtin_sqrt(x0 * x0 + sigma);
    const double alpha = x0 <= 0.0 ? norm : -norm;
    const double tau = -1.0 / (alpha * (x0 - alpha));  // 2 / v'v, v'v = 2 alpha (alpha - x0)
    e[k] = alpha;
    vs[k + 1] = x0 - alpha;
    for (int q = 0; q < nq; ++q) p[q] = SdV4{};
    for (int j = k + 1; j < n; ++j) {
      const SdV4* mj = M + j * nq;
      const double t = tau * vs[j];
      const SdV4 tv = {t, t, t, t};
      for (int q = 0; q < nq; ++q) p[q] += mj[q] * tv;  // rows <= k of p are not used
    }
    acc = SdV4{};
    for (int q = 0; q < nq; ++q) acc += p[q] * v[q];  // v is zero in rows <= k
    const double kk = 0.5 * tau * ((acc[0] + acc[1]) + (acc[2] + acc[3]));
    const SdV4 kv = {kk, kk, kk, kk};
    for (int q = 0; q < nq; ++q) w[q] = p[q] - kv * v[q];
    for (int j = k + 1; j < n; ++j) {
      SdV4* mj = M + j * nq;
      const double vj = vs[j], wj = ws[j];
      const SdV4 vv = {vj, vj, vj, vj}, wv = {wj, wj, wj, wj};
      for (int q = 0; q < nq; ++q) mj[q] -= v[q] * wv + w[q] * vv;  // rows <= k: v = 0, stale w unused
    }
  }
  if (n >= 2) {
    d[n - 2] = Ms[(n - 2) * ld + n - 2];
    e[n - 2] = Ms[(n - 2) * ld + n - 1];
  }
  d[n - 1] = Ms[(n - 1) * ld + n - 1];
}

// See Kernels::stepToBoundary. M = L^-1 dX L^-T = ((dX L^-T)' L^-T)' (dX symmetric), symmetrised,
// into M (n x n; any size).
template <int NC>
inline void stepMatrix(const double* L, const double* U, const double* dX, double* M, int n_) {
  const int n = dim<NC>(n_);
  for (int i = 0; i < n * n; ++i) M[i] = dX[i];
  rightSolveLt<NC>(L, U, M, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < j; ++i) {
      const double t = M[i + j * n];
      M[i + j * n] = M[j + i * n];
      M[j + i * n] = t;
    }
  rightSolveLt<NC>(L, U, M, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < j; ++i) M[i + j * n] = M[j + i * n] = 0.5 * (M[i + j * n] + M[j + i * n]);
}
// The step from lambda_min(M) (a lower bound): limit if M >= 0, else min(limit, -1 / lambda_min)
// (std::min's order: limit when the quotient is NaN, never beyond it).
inline double stepFromLambdaMin(double lmin, double limit) {
  if (lmin >= 0.0) return limit;
  const double s = -1.0 / lmin;
  return s < limit ? s : limit;
}
// Compile-time sizes: stepMatrix, tridiagonalize, the multisection (the runtime size:
// small_dense.cpp, the same with Eigen's tridiagonalisation).
template <int NC>
double stepFromOutsideFixed(const double* L, const double* U, const double* dX, double limit, int) {
  constexpr int n = NC;
  double M[n * n];
  stepMatrix<NC>(L, U, dX, M, n);
  if (n == 1) return stepFromLambdaMin(M[0], limit);
  double d[n], e[n];
  tridiagonalize<NC>(M, d, e);
  return stepFromLambdaMin(tridiagonalMinEigenvalue(d, e, n, -1.0 / limit), limit);
}
using StepFromOutsideFn = double (*)(const double* L, const double* U, const double* dX, double limit, int n);
// Kernels::stepToBoundary: one factorisation at the limit, else the step from outside.
template <int NC, StepFromOutsideFn kFromOutside>
double stepToBoundary(const double* L, const double* U, const double* X, const double* dX, double limit, double* w,
                      int n) {
  if (positiveDefinite<NC>(X, dX, limit, w, dim<NC>(n))) return limit;
  return kFromOutside(L, U, dX, limit, n);
}

// The table of kernels for sizes 0 (runtime) .. kMaxFixed. RuntimeSteps::from_outside: the
// runtime size's stepFromOutside (small_dense.cpp, Eigen's tridiagonalisation), or nullptr in the
// build that cannot have it (then both step kernels of size 0 are null).
struct KernelTable {
  Kernels k[kMaxFixed + 1];
};
template <int NC, class RuntimeSteps>
constexpr Kernels makeKernels() {
  if constexpr (NC > 0) {
    return Kernels{&cholesky<NC>,
                   &positiveDefinite<NC>,
                   &rightSolveLt<NC>,
                   &rightSolve<NC>,
                   &multiply<NC, false>,
                   &multiply<NC, true>,
                   &stepToBoundary<NC, &stepFromOutsideFixed<NC>>,
                   &stepFromOutsideFixed<NC>};
  } else if constexpr (RuntimeSteps::from_outside != nullptr) {
    return Kernels{&cholesky<0>,
                   &positiveDefinite<0>,
                   &rightSolveLt<0>,
                   &rightSolve<0>,
                   &multiply<0, false>,
                   &multiply<0, true>,
                   &stepToBoundary<0, RuntimeSteps::from_outside>,
                   RuntimeSteps::from_outside};
  } else {
    return Kernels{&cholesky<0>,        &positiveDefinite<0>, &rightSolveLt<0>, &rightSolve<0>,
                   &multiply<0, false>, &multiply<0, true>,   nullptr,          nullptr};
  }
}
template <class RuntimeSteps, int... I>
constexpr KernelTable kernelTable(std::integer_sequence<int, I...>) {
  return KernelTable{{makeKernels<I, RuntimeSteps>()...}};
}
