#pragma once
// The AVX build of small_dense.inc's kernels (internal to scv_sdp): the same source compiled with
// -mavx and without FMA, so every result is bitwise the baseline build's; kernelsFor() and
// choleskySolveVector() use it where the CPU has AVX. The runtime size's step lengths stay in the
// baseline build (they use Eigen, whose inline functions must not be compiled twice with different
// instruction sets).
#include "scv/sdp/small_dense.hpp"

namespace scv::sdp::dense::avx {

// Whether this build has the AVX units and the CPU runs them (the one check for both: small_dense.cpp,
// ipm_lanes_portable.cpp). Defined in the baseline build.
bool cpuHasAvx();
using SolveVectorFn = void (*)(const double* L, const double* U, double* x, int n);

// Only to be called once the CPU is known to have AVX (small_dense.cpp checks): index 0 is the
// runtime-size version, 1 .. kMaxFixed the compile-time sizes. stepToBoundary and stepFromOutside
// are null (the baseline build's are used).
const Kernels& tableUnchecked(int n);
SolveVectorFn solveVectorUnchecked();

}  // namespace scv::sdp::dense::avx
