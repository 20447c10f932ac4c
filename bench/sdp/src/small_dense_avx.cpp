// small_dense.inc compiled with -mavx (no FMA): see small_dense_avx.hpp. Nothing with external or
// inline linkage from a header may be used here (see ipm_lanes.inc).
#include "small_dense_avx.hpp"

#include <cstddef>

#if !defined(__AVX__) || defined(__FMA__)
#error "small_dense_avx.cpp must be compiled with -mavx and without FMA (bench/sdp/CMakeLists.txt)"
#endif

namespace scv::sdp::dense {
namespace {
#include "small_dense.inc"

template <int NC>
constexpr avx::Fns make() {
  return avx::Fns{&cholesky<NC>, &positiveDefinite<NC>, &rightSolveLt<NC>,
                  &rightSolve<NC>, &multiply<NC, false>, &multiply<NC, true>};
}
constexpr avx::Fns kTable[] = {make<0>(),  make<1>(),  make<2>(),  make<3>(),  make<4>(),  make<5>(),
                               make<6>(),  make<7>(),  make<8>(),  make<9>(),  make<10>(), make<11>(),
                               make<12>(), make<13>(), make<14>(), make<15>(), make<16>(), make<17>(),
                               make<18>(), make<19>(), make<20>()};
static_assert(sizeof(kTable) / sizeof(kTable[0]) == kMaxFixed + 1);
}  // namespace

namespace avx {
const Fns& tableUnchecked(int n) { return n >= 1 && n <= kMaxFixed ? kTable[n] : kTable[0]; }
SolveVectorFn solveVectorUnchecked() { return &solveVectorImpl; }
}  // namespace avx

}  // namespace scv::sdp::dense
