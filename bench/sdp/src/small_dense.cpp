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

// The runtime size's stepFromOutside (blocks above kMaxFixed: general problems, not the
// controller's): M as in stepFromOutsideFixed, tridiagonalised by Eigen, then the multisection.
double stepFromOutsideRuntime(const double* L, const double* U, const double* dX, double limit, int n) {
  Eigen::MatrixXd M = Eigen::Map<const Eigen::MatrixXd>(dX, n, n);
  rightSolveLt<0>(L, U, M.data(), n);
  M.transposeInPlace();
  rightSolveLt<0>(L, U, M.data(), n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < j; ++i) M(i, j) = M(j, i) = 0.5 * (M(i, j) + M(j, i));
  double lmin;
  if (n == 1) {
    lmin = M(0, 0);
  } else {
    Eigen::Tridiagonalization<Eigen::MatrixXd> tri(M);
    const Eigen::VectorXd d = tri.diagonal(), e = tri.subDiagonal();
    lmin = tridiagonalMinEigenvalue(d.data(), e.data(), n, -1.0 / limit);
  }
  return lmin >= 0.0 ? limit : std::min(limit, -1.0 / lmin);
}
double stepToBoundaryRuntime(const double* L, const double* U, const double* X, const double* dX, double limit,
                             double* w, int n) {
  if (positiveDefinite<0>(X, dX, limit, w, n)) return limit;
  return stepFromOutsideRuntime(L, U, dX, limit, n);
}

template <int NC, bool kWithSteps>
constexpr Kernels makeKernels() {
  static_assert(kWithSteps);
  if constexpr (NC > 0)
    return Kernels{&cholesky<NC>,        &positiveDefinite<NC>, &rightSolveLt<NC>,          &rightSolve<NC>,
                   &multiply<NC, false>, &multiply<NC, true>,   &stepToBoundaryEntry<NC>, &stepFromOutsideEntry<NC>};
  else
    return Kernels{&cholesky<0>,        &positiveDefinite<0>, &rightSolveLt<0>,       &rightSolve<0>,
                   &multiply<0, false>, &multiply<0, true>,   &stepToBoundaryRuntime, &stepFromOutsideRuntime};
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
      if (f.stepToBoundary) k[n].stepToBoundary = f.stepToBoundary;  // compile-time sizes
      if (f.stepFromOutside) k[n].stepFromOutside = f.stepFromOutside;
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
