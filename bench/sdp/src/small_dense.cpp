#include "scv/sdp/small_dense.hpp"

#include "small_dense_avx.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <utility>

namespace scv::sdp::dense {
namespace {

#include "small_dense.inc"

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
double stepFromOutside(const double* L, const double* U, const double* dX, double limit, int n_) {
  const int n = dim<NC>(n_);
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
double stepToBoundary(const double* L, const double* U, const double* X, const double* dX, double limit, double* w,
                      int n) {
  if (positiveDefinite<NC>(X, dX, limit, w, dim<NC>(n))) return limit;
  return stepFromOutside<NC>(L, U, dX, limit, n);
}

template <int NC, bool kWithSteps>
constexpr Kernels makeKernels() {
  static_assert(kWithSteps);
  return Kernels{&cholesky<NC>,        &positiveDefinite<NC>, &rightSolveLt<NC>,   &rightSolve<NC>,
                 &multiply<NC, false>, &multiply<NC, true>,   &stepToBoundary<NC>, &stepFromOutside<NC>};
}
constexpr KernelTable kTable = kernelTable<true>(std::make_integer_sequence<int, kMaxFixed + 1>{});

}  // namespace

namespace avx {
bool cpuHasAvx() {
#if defined(SCV_SDP_AVX_LANES)
  static const bool has = (__builtin_cpu_init(), __builtin_cpu_supports("avx"));
  return has;
#else
  return false;
#endif
}
}  // namespace avx

namespace {

// kTable with the Eigen-free kernels of the AVX build where the CPU has it (bitwise the same results).
struct Dispatch {
  Kernels k[kMaxFixed + 1];
  avx::SolveVectorFn solve_vector = &solveVectorImpl;
  Dispatch() {
    for (int n = 0; n <= kMaxFixed; ++n) k[n] = kTable.k[n];
#if defined(SCV_SDP_AVX_LANES)
    if (!avx::cpuHasAvx()) return;
    for (int n = 0; n <= kMaxFixed; ++n) {
      const Kernels& f = avx::tableUnchecked(n);
      k[n].cholesky = f.cholesky;
      k[n].positiveDefinite = f.positiveDefinite;
      k[n].rightSolveLt = f.rightSolveLt;
      k[n].rightSolve = f.rightSolve;
      k[n].multiply = f.multiply;
      k[n].multiplyAdd = f.multiplyAdd;
    }
    solve_vector = avx::solveVectorUnchecked();
#endif
  }
};
const Dispatch& dispatch() {
  static const Dispatch d;
  return d;
}
}  // namespace

const Kernels& kernelsFor(int n) { return n >= 1 && n <= kMaxFixed ? dispatch().k[n] : dispatch().k[0]; }
const Kernels& baselineKernelsFor(int n) { return n >= 1 && n <= kMaxFixed ? kTable.k[n] : kTable.k[0]; }

// Forward with L's columns, backward with U's (both contiguous axpys); the AVX build where the CPU has it.
void choleskySolveVector(const double* __restrict L, const double* __restrict U, double* __restrict x, int n) {
  dispatch().solve_vector(L, U, x, n);
}
void baselineCholeskySolveVector(const double* L, const double* U, double* x, int n) { solveVectorImpl(L, U, x, n); }

}  // namespace scv::sdp::dense
