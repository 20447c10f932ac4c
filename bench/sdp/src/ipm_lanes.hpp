#pragma once
// Lane groups of the IPM (internal to scv_sdp): blocks of the same size whose F_i share one
// sparsity pattern up to explicit zeros (the LMI controller's four vertex copies of eq. 27, 28 and
// 30) are stored interleaved, element (i, j) of lane l at ((j n + i) kLanes + l), and every dense
// operation of the iteration runs on the four blocks at once, one block per SIMD lane. The lane
// code performs, per lane, exactly the floating-point operations of the one-block code
// (small_dense.cpp, ipm_solver.cpp's schur), in the same order and without fused multiply-adds, so a
// lane's results are bitwise those of its block solved alone: the grouping changes the speed, not
// the iterates (IpmLanes.* tests). Why: blocks of 8-14 fill SIMD registers badly along a column and
// the small factorisations are chains of dependent divisions and square roots; four independent
// blocks side by side fill 256-bit registers and hide those latencies (docs/performance.md,
// "Vertex lanes").
//
// Two builds of the lane code: `portable` (the baseline instruction set, each 4-lane operation two
// SSE2 operations) and `avx` (the same source compiled with -mavx, no FMA), chosen at run time.
namespace scv::sdp::lanes {

constexpr int kLanes = 4;
constexpr unsigned kAllLanes = (1u << kLanes) - 1;  // a positiveDefinite mask with every lane inside

// One group's pattern for the Schur complement (and the operator), flattened: variables a = 0..nv-1
// in increasing variable order; per variable its rows (the union over the lanes, ascending), its
// upper-triangle entries (ascending (row, col), the order each block's entries have), the columns
// of G = Z^-1 F_a Y that it and the later variables read (need), and per entry L values (0 where a
// lane's block lacks the entry). L = 1 is one block alone.
struct SchurPattern {
  int n = 0, nv = 0, lanes = 1;
  const int* rows_start = nullptr;  // nv + 1
  const int* rows = nullptr;
  const int* ent_start = nullptr;  // nv + 1 (the flat entry lists below)
  const int* ent_r = nullptr;
  const int* ent_c = nullptr;
  const int* pos_r = nullptr;  // position of ent_r / ent_c in the variable's rows
  const int* pos_c = nullptr;
  const double* ent_v = nullptr;    // lanes per entry
  const int* need_start = nullptr;  // nv + 1
  const int* need = nullptr;
  // the dot products F_c . G: offsets of (r, c) and (c, r), value halved on the diagonal (lanes per entry)
  const int* off1 = nullptr;
  const int* off2 = nullptr;
  const double* half_v = nullptr;
  // per variable: k if every entry of F_a (in every lane) lies in row / column k and the variable
  // has at least 3 rows, else -1. Then F_a = e_k w' + w e_k' (w_j = the entry (k, j), w_k half the
  // diagonal entry: half_v), and Z^-1 F_a Y = (Z^-1 e_k)(Y w)' + (Z^-1 w)(Y e_k)' costs O(n) per
  // column of G instead of O(n rows).
  const int* star_k = nullptr;
};

// The group's contribution to the Schur complement: stage[p L + l] = F_c . (Z^-1 F_a Y) of lane l for
// the p-th pair (a, c >= a) in the order a = 0.., c = a.. (the caller adds the pairs to H in block order).
using SchurFn = void (*)(const SchurPattern&, const double* Zinv, const double* Y, double* Tt, double* G,
                         double* stage);

// 4-lane kernels for one compile-time block size (n <= dense::kMaxFixed), the lane analogues of
// dense::Kernels: every matrix is n x n x kLanes interleaved, 32-byte aligned.
struct LaneKernels {
  // All four lanes positive definite (false as soon as one is not, as the one-block loop stops at
  // the first block that is not).
  bool (*cholesky)(const double* A, double* L, double* U);
  // Bit l set iff lane l of A + t B is numerically positive definite.
  unsigned (*positiveDefinite)(const double* A, const double* B, double t, double* work);
  void (*rightSolve)(const double* L, const double* U, double* T);
  void (*multiply)(const double* A, const double* B, double* C);
  void (*multiplyAdd)(const double* A, const double* B, double* C);
  SchurFn schur;
};

// nullptr for n outside 1 .. dense::kMaxFixed.
const LaneKernels* portableKernels(int n);
// nullptr if n is out of range, or if this build or this CPU has no AVX.
const LaneKernels* avxKernels(int n);
// The one-block Schur contribution (L = 1) for size n (any n >= 1).
SchurFn scalarSchur(int n);

}  // namespace scv::sdp::lanes
