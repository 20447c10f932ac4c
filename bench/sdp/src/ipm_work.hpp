#pragma once
// The interior-point solver's internals (private to scv_sdp), laid out as SCS and OSQP are: the
// prepared problem (Prepared: the structure of the F_i, built once per pattern), the solver's
// workspace and iteration state (IpmWork), and one function per phase of the iteration, each in its
// own file (docs/solver.md):
//   ipm_prepare.cpp      preparePattern, setConstant: the F_i's structure, lane groups; F_0 and c
//   ipm_operator.cpp     the operator F(x), its adjoint, group storage <-> one matrix per block
//   ipm_start.cpp        startPoint: cold start, warm start, feasibility restoration
//   ipm_residuals.cpp    factorize (Cholesky of Z, Y; Z^-1), residuals (objectives, gap, mu)
//   ipm_termination.cpp  terminate (the stopping rules, best point, checkpoint), finishResult
//   ipm_schur.cpp        formSchur, factorSchur: H_ij = tr(F_i Z^-1 F_j Y) and its Cholesky factor
//   ipm_direction.cpp    predictorRhs, correctorRhs, solveDirection (the HKM direction)
//   ipm_step.cpp         stepLengths: the distances to the boundary of the cone
//   ipm_update.cpp       update: the step
//   ipm_solver.cpp       the loop over the phases (solveDirect), IpmSolver and its cache
// The phases change no floating-point operation of the single-function solver they were cut from:
// the iterates are bitwise the same (the bench's per-step log, IpmLanes.*, IpmCache.*).
#include <Eigen/Dense>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <new>
#include <vector>

#include "ipm_lanes.hpp"
#include "scv/sdp/ipm_solver.hpp"
#include "scv/sdp/small_dense.hpp"

namespace scv::sdp::ipm {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using Clock = std::chrono::steady_clock;

struct Ent {
  int r, c;
  double v;
};
// The part of one F_i that lies in one block.
struct VarBlock {
  int var;
  std::vector<Ent> ents;          // upper triangle
  std::vector<int> rows;          // distinct row indices of the full symmetric pattern
  std::vector<int> pos_r, pos_c;  // positions of each entry's row and column in `rows`
};
struct Block {
  int n;
  const dense::Kernels* k = nullptr;  // the dense kernels for size n
  MatrixXd F0;
  std::vector<VarBlock> vars;
};
// Storage of the iteration's matrices: 64-byte aligned (the lane kernels load 32-byte vectors).
template <class T>
struct AlignedAllocator {
  using value_type = T;
  AlignedAllocator() = default;
  template <class U>
  AlignedAllocator(const AlignedAllocator<U>&) {}
  T* allocate(size_t k) { return static_cast<T*>(::operator new(k * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* q, size_t) { ::operator delete(q, std::align_val_t(64)); }
  template <class U>
  bool operator==(const AlignedAllocator<U>&) const {
    return true;
  }
  template <class U>
  bool operator!=(const AlignedAllocator<U>&) const {
    return false;
  }
};
using Buf = std::vector<double, AlignedAllocator<double>>;

// The unit the iteration works on: one block (L = 1), or four blocks of one size with one
// sparsity pattern up to zeros stored interleaved (L = 4, ipm_lanes.hpp). The pattern is the union
// of the members' (variables, rows, entries), each list in the order the one-block code uses, with
// one value per lane (0 where a member lacks the entry): the lane code then performs per lane the
// operations of its block alone, plus additions of exact zeros.
struct Group {
  int n = 0, L = 1;
  std::vector<int> blocks;                 // lane -> block index (ascending)
  const dense::Kernels* k = nullptr;       // one-block kernels of size n
  const lanes::LaneKernels* lk = nullptr;  // L == 4
  lanes::SchurFn schur = nullptr;
  std::vector<int> var_index, rows_start, rows, ent_start, ent_r, ent_c, pos_r, pos_c, need_start, need, off1, off2,
      star_k;
  Buf ent_v, half_v;  // L values per entry (aligned: read as lane vectors)
  int max_rows = 1;
  std::vector<int> pair_h;  // per Schur pair (a, c >= a): the offset of H(var c, var a)
  // The operator by output element (applyOperatorGroup): per upper-triangle element (r <= c) with
  // entries, its offsets r + c n and c + r n and its entries (ascending variable order: the order
  // in which variable by variable the entries were added to it); per entry its variable.
  std::vector<int> op_start, op_off1, op_off2, op_ent, ent_x;
  Buf F0;  // n x n x L, interleaved

  lanes::SchurPattern pattern() const;
  size_t flatSize() const { return static_cast<size_t>(n) * n * L; }  // doubles per n x n x L matrix
};

struct Prepared {
  int m = 0;
  int ntot = 0;
  std::vector<Block> blocks;
  std::vector<Group> groups;                 // every block in exactly one group
  std::vector<int> block_group, block_lane;  // block -> its group and lane
  std::vector<double> normFi;                // Frobenius norms of the F_i (the cold start's scaling)
  // The constant data, loaded per solve (setConstant).
  VectorXd c;
  double normF0 = 0.0, normC = 0.0;
};

// One group's matrices in the iteration (n x n x L each, interleaved as Group::F0).
struct GroupWork {
  Buf Z, Y, AX, Rp, AdX, dZ, dY, S, Zinv, dZa, dYa, P1, LZ, UZ, LY, UY, probe, best_Z, best_Y, Tt, G;
  Buf stage, adj;  // Schur pair sums and adjoint sums, L per pair / variable
};

// Closes a phase at each boundary: one clock read, the time since the previous boundary added to
// that phase's field. No allocation, nothing else on the hot path.
struct PhaseClock {
  Clock::time_point last;
  PhaseTimings* timings = nullptr;
  void restart(Clock::time_point t) { last = t; }
  void close(double PhaseTimings::*phase) {
    const Clock::time_point now = Clock::now();
    timings->*phase += std::chrono::duration<double>(now - last).count();
    last = now;
  }
};

// The solver's workspace: the matrices and vectors of the iteration, sized once per prepared
// pattern (resize; the loop allocates nothing), and the state one solve carries from phase to
// phase (reset by startPoint). The iterate (Z, Y per group, x) lives here.
struct IpmWork {
  std::vector<GroupWork> g;
  // a binding lane's matrices copied out for the one-block step length (U, X, dX, scratch)
  std::vector<double> lane_U, lane_X, lane_dX, lane_work;
  std::vector<unsigned> probed;  // per group: lanes found inside at the scan's probe
  std::vector<char> probed_valid;
  std::vector<double> probed_at;  // the limit of that probe
  std::vector<double> block_val;  // per block: one reduction's value (summed in block order)
  VectorXd best_x;
  MatrixXd H, Hreg, LH, UH;  // the Schur complement, its regularised copy, its Cholesky factors
  VectorXd rd, rhs, dx, fy, r;

  // One solve's state.
  VectorXd x;
  double n_total = 0.0;                               // the total dimension (mu = Z.Y / n_total)
  double pobj = 0.0, dobj = 0.0, zy = 0.0, mu = 0.0;  // the current iterate's (residuals)
  bool rp_negligible = false;                         // primal residual at the rounding level (predictorRhs)
  bool refine_h = true;          // cleared by the predictor's solve when its first refinement was not needed
  double ap = 0.0, ad = 0.0;     // the last step lengths (stepLengths), then the steps taken (update)
  double sigma = 0.0;            // the corrector's centring
  int first_z = 0, first_y = 0;  // the blocks that bound the last steps (stepLengths)
  int stalled = 0;               // consecutive iterations with both steps < 1e-6
  // the best primal-feasible iterate (terminate); its matrices in the groups' best_Z, best_Y
  SolverResult best;
  double best_gap = 0.0;
  int best_iter = -1;  // the iteration `best` is from

  PhaseClock clock;
  PhaseTimings timings;

  void resize(const Prepared& P);
};

// --- ipm_prepare.cpp: the structure that depends on the F_i (i >= 1) and the block sizes only (p
// validated), and the constant data F_0 and c of p (validated, with P's pattern) into P.
Prepared preparePattern(const SdpProblem& p, SolverOptions::Lanes lanes_mode);
void setConstant(Prepared& P, const SdpProblem& p);

// --- ipm_operator.cpp
// Group storage <-> one matrix per block.
void loadGroups(const Prepared& P, const std::vector<MatrixXd>& M, Buf GroupWork::*dst, IpmWork& W);
void storeGroups(const Prepared& P, const IpmWork& W, Buf GroupWork::*src, std::vector<MatrixXd>& M);
// (W.g[q].*out) = sum_i F_i x_i per group.
void applyOperatorGroups(const Prepared& P, const VectorXd& x, IpmWork& W, Buf GroupWork::*out);
// out_i = sum over blocks (in block order) of F_i . S.
void applyAdjointGroups(const Prepared& P, IpmWork& W, Buf GroupWork::*src, VectorXd& out);

// --- ipm_start.cpp: the starting point into W.x and the groups' Z, Y; resets the solve's state.
void startPoint(const Prepared& P, IpmWork& W, const WarmStart* warm);

// --- ipm_residuals.cpp
// Cholesky factors of Z and Y, Z^-1; false if one of them is not positive definite.
bool factorize(const Prepared& P, IpmWork& W);
// Rp, F(Y), rd and the objectives, gap, residuals and mu of the current iterate into W and res.
void residuals(const Prepared& P, IpmWork& W, const SolverOptions& o, int iter, SolverResult& res);

// --- ipm_termination.cpp
// Records the best point and the checkpoint, then applies the stopping rules: true (res.status
// set) if the iteration stops at this iterate.
bool terminate(const Prepared& P, IpmWork& W, const SolverOptions& o, int iter, Clock::time_point t0,
               SolverResult& res);
// The returned point: the last iterate, or the best one (near_optimal); its Z and Y if asked for.
void finishResult(const Prepared& P, IpmWork& W, const SolverOptions& o, SolverResult& res);

// --- ipm_schur.cpp: W.H, then its Cholesky factor in W.LH, W.UH (false: not positive definite
// even regularised).
void formSchur(const Prepared& P, IpmWork& W);
bool factorSchur(const Prepared& P, IpmWork& W);

// --- ipm_direction.cpp: the right-hand sides (into the groups' S) and the direction (dx, dZ, dY).
void predictorRhs(const Prepared& P, IpmWork& W);
// sigma from the predictor's step lengths (W.ap, W.ad); keeps the predictor's direction in dZa, dYa.
void correctorRhs(const Prepared& P, IpmWork& W, const SolverOptions& o);
void solveDirection(const Prepared& P, IpmWork& W);

// --- ipm_step.cpp: the step lengths to the boundary of (dZ, dY) into W.ap, W.ad.
void stepLengths(const Prepared& P, IpmWork& W, const SolverOptions& o);

// --- ipm_update.cpp: the step along (dx, dZ, dY) with the step fraction; false if the direction is
// not finite or the steps have stalled (numerical_error).
bool update(const Prepared& P, IpmWork& W, const SolverOptions& o);

// --- helpers shared by the phases ---

// The sum of elem(0) ... elem(s - 1) in the order of Eigen 3.4's vectorised reduction with
// 2-double packets (SSE2: the baseline build's `M.squaredNorm()`, `A.cwiseProduct(B).sum()`):
// two packet accumulators over groups of four, combined, then the odd tail. Written out so that the
// lanes reproduce the one-block code's sums exactly (and independently of Eigen's build flags).
// L interleaved sequences at once (lane l: elem(L k + l)) into out[0 .. L), the same order per lane.
template <int L, class F>
inline void eigenOrderSum(int s, F elem, double* out) {
  double p0[L], p1[L], q0[L], q1[L];
  if (s < 2) {
    for (int l = 0; l < L; ++l) out[l] = s == 1 ? elem(l) : 0.0;
    return;
  }
  const int end2 = (s / 4) * 4, end = (s / 2) * 2;
  for (int l = 0; l < L; ++l) {
    p0[l] = elem(l);
    p1[l] = elem(L + l);
  }
  if (end > 2) {
    for (int l = 0; l < L; ++l) {
      q0[l] = elem(2 * L + l);
      q1[l] = elem(3 * L + l);
    }
    for (int i = 4; i < end2; i += 4)
      for (int l = 0; l < L; ++l) {
        p0[l] += elem(i * L + l);
        p1[l] += elem((i + 1) * L + l);
        q0[l] += elem((i + 2) * L + l);
        q1[l] += elem((i + 3) * L + l);
      }
    for (int l = 0; l < L; ++l) {
      p0[l] += q0[l];
      p1[l] += q1[l];
    }
    if (end > end2)
      for (int l = 0; l < L; ++l) {
        p0[l] += elem(end2 * L + l);
        p1[l] += elem((end2 + 1) * L + l);
      }
  }
  for (int l = 0; l < L; ++l) {
    out[l] = p0[l] + p1[l];
    for (int i = end; i < s; ++i) out[l] += elem(i * L + l);
  }
}

// Per block of group g: W.block_val[block] = eigenOrderSum over the block's n^2 elements of f(q),
// q the element's index in the interleaved arrays.
template <class F>
inline void blockSums(const Group& g, IpmWork& W, F f) {
  double v[lanes::kLanes];
  if (g.L == 1)
    eigenOrderSum<1>(g.n * g.n, f, v);
  else
    eigenOrderSum<lanes::kLanes>(g.n * g.n, f, v);
  for (int l = 0; l < g.L; ++l) W.block_val[g.blocks[l]] = v[l];
}

// The sum of W.block_val in block order (the one-block loop's accumulation order).
inline double sumInBlockOrder(const IpmWork& W) {
  double t = 0.0;
  for (double v : W.block_val) t += v;
  return t;
}

// M = (M + M') / 2 per lane (as symmetrize below, on the interleaved storage)
template <int L>
inline void symmetrizeLanes(int n, double* __restrict M) {
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < j; ++i) {
      double* __restrict u = M + (static_cast<size_t>(j) * n + i) * L;  // (i, j) and (j, i): disjoint
      double* __restrict v = M + (static_cast<size_t>(i) * n + j) * L;
      for (int l = 0; l < L; ++l) u[l] = v[l] = 0.5 * (u[l] + v[l]);
    }
}
inline void symmetrizeGroup(const Group& g, double* M) {
  if (g.L == 1)
    symmetrizeLanes<1>(g.n, M);
  else
    symmetrizeLanes<lanes::kLanes>(g.n, M);
}

// The dense kernels on a group's storage: the one-block kernels (L = 1) or the lane kernels.
inline bool groupCholesky(const Group& g, const double* A, double* Lf, double* U) {
  return g.L == 1 ? g.k->cholesky(A, Lf, U, g.n) : g.lk->cholesky(A, Lf, U);
}
// Bit l set iff lane l of A + t B is positive definite (allLanes(g): all of them).
inline unsigned groupPositiveDefinite(const Group& g, const double* A, const double* B, double t, double* work) {
  return g.L == 1 ? (g.k->positiveDefinite(A, B, t, work, g.n) ? 1u : 0u) : g.lk->positiveDefinite(A, B, t, work);
}
inline unsigned allLanes(const Group& g) { return (1u << g.L) - 1; }
inline void groupRightSolve(const Group& g, const double* Lf, const double* U, double* T) {
  if (g.L == 1)
    g.k->rightSolve(Lf, U, T, g.n);
  else
    g.lk->rightSolve(Lf, U, T);
}
// C = A B, or C += A B with add
inline void groupMultiply(const Group& g, const double* A, const double* B, double* C, bool add) {
  if (g.L == 1)
    (add ? g.k->multiplyAdd : g.k->multiply)(A, B, C, g.n);
  else
    (add ? g.lk->multiplyAdd : g.lk->multiply)(A, B, C);
}

inline void setIdentityGroup(const Group& g, double* M) {
  const int n = g.n, L = g.L;
  std::fill(M, M + static_cast<size_t>(n) * n * L, 0.0);
  for (int i = 0; i < n; ++i)
    for (int l = 0; l < L; ++l) M[(static_cast<size_t>(i) * n + i) * L + l] = 1.0;
}

}  // namespace scv::sdp::ipm
