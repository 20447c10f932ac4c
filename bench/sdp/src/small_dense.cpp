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
// controller's): stepMatrix, tridiagonalised by Eigen, then the multisection.
double stepFromOutsideRuntime(const double* L, const double* U, const double* dX, double limit, int n) {
  Eigen::MatrixXd M(n, n);
  stepMatrix<0>(L, U, dX, M.data(), n);
  if (n == 1) return stepFromLambdaMin(M(0, 0), limit);
  Eigen::Tridiagonalization<Eigen::MatrixXd> tri(M);
  const Eigen::VectorXd d = tri.diagonal(), e = tri.subDiagonal();
  return stepFromLambdaMin(tridiagonalMinEigenvalue(d.data(), e.data(), n, -1.0 / limit), limit);
}
struct RuntimeSteps {
  static constexpr StepFromOutsideFn from_outside = &stepFromOutsideRuntime;
};
constexpr KernelTable kTable = kernelTable<RuntimeSteps>(std::make_integer_sequence<int, kMaxFixed + 1>{});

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
