// small_dense.inc compiled with -mavx (no FMA): see small_dense_avx.hpp. Nothing with external or
// inline linkage from a header may be used here (see ipm_lanes.inc).
#include "small_dense_avx.hpp"

#include <cstddef>
#include <utility>

#if !defined(__AVX__) || defined(__FMA__)
#error "small_dense_avx.cpp must be compiled with -mavx and without FMA (bench/sdp/CMakeLists.txt)"
#endif

namespace scv::sdp::dense {
namespace {
#include "small_dense.inc"

// the runtime size's step kernels use Eigen: only the baseline build has them
struct NoRuntimeSteps {
  static constexpr StepFromOutsideFn from_outside = nullptr;
};
constexpr KernelTable kTable = kernelTable<NoRuntimeSteps>(std::make_integer_sequence<int, kMaxFixed + 1>{});
}  // namespace

namespace avx {
const Kernels& tableUnchecked(int n) { return n >= 1 && n <= kMaxFixed ? kTable.k[n] : kTable.k[0]; }
SolveVectorFn solveVectorUnchecked() { return &solveVectorImpl; }
}  // namespace avx

}  // namespace scv::sdp::dense
