#pragma once
// The production SDP solver: an infeasible-start primal-dual interior-point method (Mehrotra
// predictor-corrector, HKM direction) for small dense block-diagonal SDPs in the convention of
// sdp_problem.hpp. Written for the controller's online problems: a few dozen variables, blocks of
// size <= ~40, each variable touching few entries. The Schur complement
//   H_ij = tr(F_i Z^-1 F_j Y)
// is formed block by block from the sparse F_i (only the rows an F_i touches enter the products),
// and factorised densely (m is small).
#include <Eigen/Dense>
#include <memory>
#include <string>
#include <vector>

#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp {

enum class SolverStatus {
  kOptimal,     // gap and both residuals below tolerance
  kInfeasible,  // primal (LMI) infeasible: a dual ray Y with F_i.Y = 0, F_0.Y > 0 was found
  kUnbounded,   // dual infeasible: c'x -> -inf along a feasible ray
  kMaxIterations,
  kNumericalError,      // Schur complement not positive definite, or no progress
  kTimeBudgetExceeded,  // stopped at the caller's wall-time budget
  // The iteration stalled (numerical_error, max_iter or the stall stop, stall_iterations) after a
  // point that is primal feasible to feasibility_tolerance with a relative gap below
  // near_optimal_gap and a dual residual below 1e-3: x is that point, usable (its constraints
  // hold), its objective accurate to about that gap.
  // (CSDP's analogue is "partial success".)
  kNearOptimal,
};
const char* toString(SolverStatus s);  // "optimal", "infeasible", ... (used in JSON output)

struct SolverOptions {
  int max_iterations = 60;
  double gap_tolerance = 1e-9;  // (c'x - F0.Y) / (gap_offset + |c'x| + |F0.Y|)
  // The constant of the relative gap's denominator. A caller that solves a scaled copy of its
  // problem (objective multiplied by s) keeps the original problem's criterion with gap_offset = s.
  double gap_offset = 1.0;
  double feasibility_tolerance = 1e-9;  // relative primal residual
  // Relative dual residual. Near the optimum of badly scaled problems the Schur complement is
  // ill-conditioned (cond ~ 1e16) and the dual residual stalls around 1e-6 while the primal point
  // is feasible to 1e-12; callers that only use x may relax this.
  double dual_feasibility_tolerance = 1e-9;
  double near_optimal_gap = 1e-5;  // see SolverStatus::kNearOptimal
  // false: SolverResult::Z and Y are left empty (x, the objectives and the checkpoint are
  // returned as usual). Storing them per block and expanding the arrow presolve's blocks back
  // cost ~6 % of the LMI controller's step, which uses x and the checkpoint only.
  bool result_matrices = true;
  double time_budget_ms = 0.0;  // <= 0: no budget
  double step_fraction = 0.95;  // fraction of the distance to the boundary
  // > step_fraction: the fraction grows with the step, clamp(0.9 + 0.09 min(ap, ad), step_fraction,
  // max_step_fraction) (SDPT3's rule): fewer iterations near the optimum, same end point.
  double max_step_fraction = 0.0;
  // Mehrotra's centring rule sigma = (mu_aff / mu)^sigma_exponent (mu_aff: the complementarity
  // after the predictor's steps). 3 is Mehrotra's; warm-started solves that begin far from the
  // new problem's central path do better with 1 (less aggressive centring-off; measured on the
  // LMI controller's loop, docs/performance.md "IPM iterations").
  double sigma_exponent = 3.0;
  // > 0: once a primal-feasible iterate with relative gap below near_optimal_gap has been seen
  // (the point a stall returns, see kNearOptimal), stop after this many further iterations that
  // do not improve on its gap, or at once at an iterate whose gap is 10x worse than its, and
  // return it as near_optimal. Near the optimum of ill-conditioned problems the dual residual then
  // typically grows while the gap stagnates, and the iteration otherwise runs on until a
  // factorisation fails or max_iterations. 0: off.
  int stall_iterations = 0;
  bool verbose = false;  // one line per iteration on stderr
  // > 0: SolverResult::checkpoint keeps the first iterate whose relative gap is below this and
  // whose primal residual is below checkpoint_gap too: a well-centred interior point near the
  // optimum, the starting point for the next, nearby problem (see WarmStart).
  double checkpoint_gap = 0.0;
  // Exact presolve (arrow_compression.hpp): identity-tail arrow blocks [a, w'; w, I] whose w spans
  // fewer dimensions than the tail are solved as the smaller congruent block; x, Z, Y and the
  // final Z, Y are returned in the original blocks; the checkpoint keeps the reduced blocks (the
  // warm start of the next presolved solve; see ipm_solver.cpp). Off by default (the generic
  // solver keeps its results' shapes); the LMI controller switches it on.
  bool compress_arrows = false;
  // Vertex lanes: blocks of the same size whose F_i have one sparsity pattern up to zeros (an
  // LMI's copies at the polytope's vertices) are stored interleaved and iterated four at a time, one
  // block per SIMD lane (src/ipm_lanes.hpp). The lane code performs each block's operations
  // exactly, so the iterates and results are bitwise those of kOff; only the speed differs.
  // kAuto: the AVX build of the lane kernels where the CPU has AVX, else the portable one;
  // kPortable: the portable build always; kOff: every block alone (the reference path).
  enum class Lanes { kAuto, kPortable, kOff };
  Lanes lanes = Lanes::kAuto;
};

// Optional starting point. x alone: Z is the slack Z(x) shifted to be positive definite, Y as for a
// cold start. x, Z and Y (e.g. the previous step's solution): Z and Y are pulled towards the
// centre by `recentre` (a fraction of their mean eigenvalue added to the diagonal) so that the
// iteration does not start on the boundary. SolverResult::checkpoint is a WarmStart with
// recentre = 0: an interior iterate that is used as it is (what the LMI controller does).
struct WarmStart {
  Eigen::VectorXd x;
  std::vector<Eigen::MatrixXd> Z, Y;
  double recentre = 0.1;
  // Feasibility restoration (optional; used with x, Z and Y): a direction d in x's space with
  // F(d) = sum_i d_i F_i >= 0 on every block, i.e. a recession direction of the primal feasible
  // set (the LMI controller's: every variable but the moves, LmiOnlineProblem::recessionDirection).
  // Before the first iteration the solver moves x to x + a d with the smallest a >= 0 (to 5 %,
  // by bisection on Cholesky probes) at which the new problem's slack Z(x + a d) dominates
  // `ray_margin` times the warm Z on every block, and starts from Z = Z(x + a d): a primal-feasible
  // start that is no nearer any block's boundary, in the metric of the warm Z, than
  // ray_margin of the warm point. Why: the warm point of a changed F_0 is otherwise primal
  // infeasible, and its Newton directions, which remove that residual in one full step, hit the
  // boundary after steps of 0.03-0.3 for several iterations (docs/performance.md, "Warm start
  // restoration"). If no a <= 1e6 reaches the margin (d is no such direction, or a block d does
  // not move lacks the margin), the warm start is used as it is. An empty ray: off. A ray of the
  // wrong size or with non-finite entries is std::invalid_argument from solve(), as is a
  // ray_margin outside (0, 1].
  Eigen::VectorXd ray;
  double ray_margin = 0.7;
};

// Where one solve's time went, by the solver's phases (docs/solver.md; each phase is one file of
// src/): wall-clock seconds, summed over the solve's iterations for the per-iteration phases. One
// steady_clock read per phase boundary. Sums of several solves add (operator+=).
struct PhaseTimings {
  double prepare = 0.0;          // per solve: validation, pattern (when not cached), F_0 and c, presolve
  double start = 0.0;            // per solve: start point, warm start, feasibility restoration
  double factorize = 0.0;        // Cholesky factors of Z and Y, Z^-1
  double residuals = 0.0;        // residuals, objectives, gap
  double termination = 0.0;      // stopping rules, best point, checkpoint
  double schur = 0.0;            // forming the Schur complement H
  double schur_factorize = 0.0;  // its Cholesky factorisation (regularised if needed)
  double predictor = 0.0;        // predictor right-hand side and direction
  double corrector = 0.0;        // centring, corrector right-hand side and direction
  double step_lengths = 0.0;     // distances to the boundary (predictor's and corrector's)
  double update = 0.0;           // the step
  double finish = 0.0;           // per solve: the returned point, its Z and Y (expanded from the presolve)
  int iterations = 0;            // iterations of the solve(s) (SolverResult::iterations)
  int solves = 0;

  double total() const;
  PhaseTimings& operator+=(const PhaseTimings& other);
};

struct SolverResult {
  SolverStatus status = SolverStatus::kNumericalError;
  double primal_objective = 0.0;  // c'x
  double dual_objective = 0.0;    // F_0 . Y
  int iterations = 0;
  double solve_time_ms = 0.0;
  double primal_infeasibility = 0.0;  // ||sum F_i x_i - F_0 - Z|| / (1 + ||F_0||)
  double dual_infeasibility = 0.0;    // ||c - F(Y)|| / (1 + ||c||)
  double relative_gap = 0.0;
  Eigen::VectorXd x;
  std::vector<Eigen::MatrixXd> Z, Y;  // primal slack and dual matrix, one dense matrix per block
  // The iterate kept by SolverOptions::checkpoint_gap (empty x if none was reached).
  WarmStart checkpoint;
  PhaseTimings timings;
};

// One of kOptimal's tolerances that a result misses: the measure (named as in SolverResult and in
// `scvbench sdp solve`'s JSON), its value at the returned point and the tolerance it had to be below.
struct UnmetTolerance {
  const char* name;  // "gap", "primal_infeasibility" or "dual_infeasibility"
  double value = 0.0, tolerance = 0.0;
};
// The tolerances of o (gap_tolerance, feasibility_tolerance, dual_feasibility_tolerance) that r's
// returned point misses, in that order: empty for kOptimal; for kNearOptimal, which of them made
// the point near optimal only (docs/solver.md, "Statuses").
std::vector<UnmetTolerance> unmetTolerances(const SolverResult& r, const SolverOptions& o);

// The solver keeps the prepared structure of its last problem (the F_i, i >= 1: index lists,
// the arrow presolve's bases, workspaces): a problem with exactly the same block sizes and F_i
// (entries compared one by one, values bitwise) re-uses it and only validates and loads F_0 and c,
// which is what the controller's steps are. The result is exactly (bitwise) that of a fresh
// solver. A copy starts without the cache. solve() is const but updates the cache: one IpmSolver
// must not solve in two threads at once (give each thread its own).
class IpmSolver {
 public:
  explicit IpmSolver(SolverOptions options = {});
  ~IpmSolver();
  IpmSolver(const IpmSolver& other);
  IpmSolver& operator=(const IpmSolver& other);
  IpmSolver(IpmSolver&&) noexcept;
  IpmSolver& operator=(IpmSolver&&) noexcept;

  SolverOptions& options() { return options_; }
  // Throws std::invalid_argument if the problem does not validate.
  SolverResult solve(const SdpProblem& problem, const WarmStart* warm = nullptr) const;
  // How many solves prepared their problem's structure afresh (the others re-used the cache).
  int preparations() const;
  // How many lane groups (SolverOptions::lanes) the last solve's prepared pattern has (0 before a solve).
  int laneGroups() const;
  // Whether Lanes::kAuto runs the AVX build of the lane kernels here (x86-64 build, CPU with AVX).
  static bool avxLanesAvailable();

 private:
  struct Cache;
  SolverOptions options_;
  mutable std::unique_ptr<Cache> cache_;
};

}  // namespace scv::sdp
