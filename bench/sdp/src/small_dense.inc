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
inline bool choleskyLeftLooking(const double* __restrict A, double* __restrict L, int n) {
  double acc[kMaxBuffered];
  for (int j = 0; j < n; ++j) {
    const double* aj = A + static_cast<std::ptrdiff_t>(j) * n;
    for (int r = j; r < n; ++r) acc[r] = aj[r];
    for (int k = 0; k < j; ++k) {
      const double* lk = L + static_cast<std::ptrdiff_t>(k) * n;
      const double l = lk[j];
      for (int r = j; r < n; ++r) acc[r] -= lk[r] * l;
    }
    const double d = acc[j];
    if (!(d > 0.0)) return false;  // also NaN
    const double s = __builtin_sqrt(d), inv = 1.0 / s;
    double* lj = L + static_cast<std::ptrdiff_t>(j) * n;
    for (int r = 0; r < j; ++r) lj[r] = 0.0;
    lj[j] = s;
    for (int r = j + 1; r < n; ++r) lj[r] = acc[r] * inv;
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

// The table of kernels for sizes 0 (runtime) .. kMaxFixed. kWithSteps: the step-length kernels
// (stepToBoundary, stepFromOutside: small_dense.cpp, Eigen) are filled in; otherwise they are null.
struct KernelTable {
  Kernels k[kMaxFixed + 1];
};
template <int NC, bool kWithSteps>
constexpr Kernels makeKernels();
template <bool kWithSteps, int... I>
constexpr KernelTable kernelTable(std::integer_sequence<int, I...>) {
  return KernelTable{{makeKernels<I, kWithSteps>()...}};
}
