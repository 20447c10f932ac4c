#include "scv/sdp/small_dense.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace scv::sdp::dense {
namespace {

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
    const double s = std::sqrt(d);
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
    const double s = std::sqrt(d), inv = 1.0 / s;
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
    const double s = std::sqrt(d), inv = 1.0 / s;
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

// Smallest eigenvalue of the symmetric tridiagonal (a, b) by Sturm-sequence bisection, as a lower
// bound (the step stays inside the cone) to 1e-7 relative: the step is -1 / lambda_min, so the
// tolerance is relative to lambda_min itself, not to the spectral radius (a block whose largest
// eigenvalue is 1e3 x |lambda_min| would otherwise get a step short by up to 1 %, which undoes the
// 0.99 step fraction). `floor` (< 0) if no eigenvalue is below it (all those give the same
// capped step).
inline double tridiagonalMinEigenvalue(const double* a, const double* b, int n, double floor) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int i = 0; i < n; ++i) {
    const double r = (i > 0 ? std::fabs(b[i - 1]) : 0.0) + (i < n - 1 ? std::fabs(b[i]) : 0.0);
    lo = std::min(lo, a[i] - r);
    hi = std::max(hi, a[i] + r);
  }
  auto countBelow = [&](double x) {  // eigenvalues < x
    int cnt = 0;
    double q = a[0] - x;
    if (q < 0) ++cnt;
    for (int i = 1; i < n; ++i) {
      if (q == 0.0) q = 1e-300;
      q = a[i] - x - b[i - 1] * b[i - 1] / q;
      if (q < 0) ++cnt;
    }
    return cnt;
  };
  if (floor > lo && countBelow(floor) == 0) return floor;
  hi = std::min(hi, floor);
  // hi <= floor < 0. From finite bounds, ~100 halvings reach the tolerance; the cap ends the loop
  // on non-finite data (lo = -inf from an overflowed dX), which the IPM then rejects (dx finite).
  for (int it = 0; it < 200 && hi - lo > 1e-7 * std::fabs(hi); ++it) {
    const double mid = 0.5 * (lo + hi);
    if (countBelow(mid) >= 1) hi = mid;
    else lo = mid;
  }
  return lo;
}

// See Kernels::stepToBoundary. M = L^-1 dX L^-T = ((dX L^-T)' L^-T)' (dX symmetric), symmetrised,
// tridiagonalised (Householder, Eigen, at the block's size), then bisection.
template <int NC>
double stepToBoundary(const double* L, const double* U, const double* X, const double* dX, double limit, double* w,
                      int n_) {
  const int n = dim<NC>(n_);
  if (positiveDefinite<NC>(X, dX, limit, w, n)) return limit;
  constexpr int kN = NC > 0 ? NC : Eigen::Dynamic;
  using Mat = Eigen::Matrix<double, kN, kN>;
  Mat M = Eigen::Map<const Mat>(dX, n, n);
  rightSolveLt<NC>(L, U, M.data(), n);
  M.transposeInPlace();
  rightSolveLt<NC>(L, U, M.data(), n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < j; ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
  double lmin;
  if (n == 1) {
    lmin = M(0, 0);
  } else {
    Eigen::Tridiagonalization<Mat> tri(M);
    const auto d = tri.diagonal();
    const auto e = tri.subDiagonal();
    double a[NC > 0 ? NC : 1], b[NC > 0 ? NC : 1];
    if constexpr (NC > 0) {
      for (int i = 0; i < n; ++i) a[i] = d[i];
      for (int i = 0; i + 1 < n; ++i) b[i] = e[i];
      lmin = tridiagonalMinEigenvalue(a, b, n, -1.0 / limit);
    } else {
      const Eigen::VectorXd dv = d, ev = e;
      lmin = tridiagonalMinEigenvalue(dv.data(), ev.data(), n, -1.0 / limit);
    }
  }
  return lmin >= 0.0 ? limit : std::min(limit, -1.0 / lmin);
}

template <int NC>
constexpr Kernels make() {
  return Kernels{&cholesky<NC>, &positiveDefinite<NC>, &rightSolveLt<NC>, &rightSolve<NC>,
                 &multiply<NC, false>, &multiply<NC, true>, &stepToBoundary<NC>};
}

constexpr Kernels kTable[] = {make<0>(),  make<1>(),  make<2>(),  make<3>(),  make<4>(),  make<5>(),
                              make<6>(),  make<7>(),  make<8>(),  make<9>(),  make<10>(), make<11>(),
                              make<12>(), make<13>(), make<14>(), make<15>(), make<16>(), make<17>(),
                              make<18>(), make<19>(), make<20>()};
static_assert(sizeof(kTable) / sizeof(kTable[0]) == kMaxFixed + 1);

}  // namespace

const Kernels& kernelsFor(int n) { return n >= 1 && n <= kMaxFixed ? kTable[n] : kTable[0]; }

// Forward with L's columns, backward with U's (both contiguous axpys).
void choleskySolveVector(const double* __restrict L, const double* __restrict U, double* __restrict x, int n) {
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

}  // namespace scv::sdp::dense
