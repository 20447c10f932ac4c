// The lane kernels compiled with -mavx (and without FMA: the results are bitwise the portable
// build's), used when the CPU has AVX (ipm_lanes.hpp). This file is built with -mavx: it must not
// use anything with external or inline linkage from a header (see ipm_lanes.inc).
#include <immintrin.h>

#include <utility>

#include "ipm_lanes.hpp"
#include "scv/sdp/small_dense.hpp"

#if !defined(__AVX__) || defined(__FMA__)
#error "ipm_lanes_avx.cpp must be compiled with -mavx and without FMA (bench/sdp/CMakeLists.txt)"
#endif

namespace scv::sdp::lanes {
namespace {
#include "ipm_lanes.inc"
}  // namespace

// Only called once the CPU is known to have AVX (avxKernels, in the portable build: this file's
// code may use AVX instructions anywhere).
const LaneKernels* avxKernelTable(int n) { return laneKernelsFor(n); }
SchurFn avxScalarSchur(int n) { return scalarSchurFor(n); }

}  // namespace scv::sdp::lanes
