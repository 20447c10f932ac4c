// The lane kernels built for the baseline instruction set (each 4-lane operation is two SSE2
// operations on x86-64), and the one-block Schur contribution used by ungrouped blocks.
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include <utility>

#include "ipm_lanes.hpp"
#include "scv/sdp/small_dense.hpp"
#include "small_dense_avx.hpp"

// V (4 doubles) in functions of a build without AVX: internal linkage, so the ABI note does not apply.
#pragma GCC diagnostic ignored "-Wpsabi"

namespace scv::sdp::lanes {
namespace {
#include "ipm_lanes.inc"
}  // namespace

#if defined(SCV_SDP_AVX_LANES)
const LaneKernels* avxKernelTable(int n);  // ipm_lanes_avx.cpp
SchurFn avxScalarSchur(int n);
using dense::avx::cpuHasAvx;
const LaneKernels* avxKernels(int n) { return cpuHasAvx() ? avxKernelTable(n) : nullptr; }
#else
const LaneKernels* avxKernels(int) { return nullptr; }
#endif

const LaneKernels* portableKernels(int n) { return laneKernelsFor(n); }
SchurFn scalarSchur(int n) {
#if defined(SCV_SDP_AVX_LANES)
  if (cpuHasAvx()) return avxScalarSchur(n);  // the same operations, 4-wide (bitwise the same sums)
#endif
  return scalarSchurFor(n);
}

}  // namespace scv::sdp::lanes
