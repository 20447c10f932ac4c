#pragma once
// The paper's robust LMI predictive controllers (section III), on the tracking error
//   e(k) = x(k) - x_ref(k),  du(k) = u(k) - u_trim,  e(k+1) = A e(k) + Ad e(k-d) + B du(k)
// (a constant depth is an equilibrium since A(:,1) + Ad(:,1) = 0 and B u_trim + G = 0).
//
// Decision variables of the online SDP at step k (see docs/controller.md for every choice):
//   U = [du(k); ...; du(k+N-1)]       N free control moves (none for lmi-ordinary, N = 0)
//   lambda1 >= sum_{i=1}^{N-1} |e(k+i)|^2_Qbar + sum_{i=0}^{N-1} |du(k+i)|^2_Rbar    (eq. 27, per vertex)
//   lambda2 >= V(k+N) = e(k+N)' P e(k+N) + sum_{j=1}^{d} (Cd e(k+N-j))' Pd~ (Cd e(k+N-j))   (eq. 28)
//   terminal law du = K1 e + K2 e(k-d), K2 = K2~ Cd, with P = lambda2 Q^-1, Pd~ = lambda2 Kd~^-1 and
//   the Lyapunov-Krasovskii decrease at every vertex (eq. 30, Y1 = K1 E1, Y2 = K2~ E2)
// minimising lambda1 + lambda2. Predictions inside eqs. 27/28 use one vertex for the whole horizon
// (l = 4 vertices -> 12 LMIs for N = 3, as in the paper).
#include <Eigen/Dense>
#include <array>
#include <deque>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "scv/control/controller.hpp"
#include "scv/sdp/ipm_solver.hpp"
#include "scv/sdp/lmi_problem.hpp"
#include "scv/sdp/sdp_problem.hpp"

namespace YAML {
class Node;
}

namespace scv::control {

class LmiRateProblem;
struct RateSolution;

struct LmiControllerConfig {
  int horizon = 3;  // N; forced to 0 by lmi-ordinary and sfc
  // lmi-fcv: the largest horizon a scenario may ask for (checked when the scenario loads): the
  // online problem's memory and construction time grow about 3.3x per step of N.
  int max_horizon = 10;
  Eigen::Vector4d q_weights{1.0, 0.01, 1.0, 0.001};  // Qbar = diag, on [z, w, theta, q]
  Eigen::Vector2d r_weights{1.0, 1.0};               // Rbar = diag, on [delta_f, delta_c]
  // "common": one P, Pd~ for all vertices (decrease certified for any time variation of the
  // parameters inside the polytope; slack E1 = Q, E2 = Kd~, which loses nothing with a common P).
  // "vertex": P_i, Pd~_i per vertex with slack E1, E2, as printed in the paper (decrease certified
  // for a parameter frozen at any point of the polytope).
  std::string lyapunov = "common";
  double time_budget_ms = 6.0;  // per solve; <= 0 disables (deterministic lockstep runs)
  // lmi-fcv: start the IPM from the previous step's checkpoint (and the first step from the online
  // problem solved at construction for sfc_design_error); a failed warm solve is retried cold.
  // Ignored by lmi-ordinary (its recovered law is not unique at the optimum) and sfc.
  bool warm_start = true;
  double gap_tolerance = 1e-7;  // IPM relative gap and feasibility tolerances
  int max_iterations = 50;
  // Coordinates of the LMIs: e~ = diag(state_scale) e (an equivalent problem; balances P for the IPM).
  Eigen::Vector4d state_scale{1.0, 1.0, 1.0, 1.0};
  Eigen::Vector4d sfc_design_error{-1.0, 0.0, 0.0, 0.0};  // sfc: e = x - x_ref the gains are designed at
  // lmi-ordinary / sfc (and the offline design): the N = 0 optimum does not fix K1, K2 (a face of
  // optima). "min-norm": the objective gets + tie_break_weight * |v|^2 / lambda2 with v = (Q, Kd~,
  // Y1, Y2[, E1, E2]), strictly convex in v, so one minimiser (docs/controller.md, choice 16).
  // "none": the paper's objective alone (the law is then the IPM's final iterate on the face).
  std::string tie_break = "min-norm";
  double tie_break_weight = 1e-4;  // adds ~2e-4 relative to lambda2 on the 1 m step (measured)
  // lmi-fcv with lyapunov "common": the online solve uses eq. 30 split by Schur complements into
  // one (10 + 2r) block [S - M, W'; W, D] and one (8 + r) block [M, G_i'; G_i, Q] per vertex with
  // a new symmetric (4 + r) unknown M (LmiOnlineProblem::Eq30Form::kSplit, an exact
  // reformulation, docs/controller.md choice 18); lastSdp() and sdp export keep the paper's LMIs.
  // Ignored by lmi-ordinary, sfc and "vertex".
  bool eq30_split = true;
  // The IPM's vertex lanes (scv::sdp::SolverOptions::lanes): "auto" (AVX lane kernels where the CPU has it),
  // "portable" (their baseline build) or "off" (one block at a time). All three give
  // bitwise the same solves; only the speed differs (docs/controller.md, solver tolerances).
  std::string lanes = "auto";
  // Actuator bounds in the LMIs (docs/constrained.md): "auto" (on whenever the scenario's actuator
  // section has a travel or rate limit on), "on", "off" (the paper's unconstrained problem).
  std::string constraints = "auto";
  // Weight of the slack that relaxes the terminal law's bound when no point keeps it (per rad^2 of
  // relaxed squared bound; the rate form divides it by the smallest squared bound of each kind).
  double slack_weight = 1e4;
  // With a rate limit the constrained problem is in rate form (lmi_rate_problem.hpp): the weight
  // Rv of the moves v = du(k) - du(k-1), per channel [delta_f, delta_c].
  Eigen::Vector2d rate_weights{0.1, 0.1};
  // The polytope the LMIs are designed on: the model's (pi1, pi3) ranges times this factor, in
  // (0, 1]. 1: the paper's (the decrease certified wherever the transom planes); smaller: the
  // certificate covers light planing only, and hard wall contacts are outside it. 0 (the key's
  // "auto", the default): 1 without actuator bounds in the LMIs, kBoundedPolytopeScale with them
  // (docs/constrained.md: with +/-0.5 rad and 10 rad/s the full polytope certifies millimetres).
  double polytope_scale = 0.0;
  // The rate form's terminal set (docs/constrained.md): "online" (Q, Kd~, Y1, Y2 decision variables,
  // the decrease LMIs in every step's SDP) or "scaled" (the offline design's set times a scalar:
  // the decrease LMIs certified once at construction and dropped; lmi-fcv and sfc, needs a rate limit).
  std::string terminal = "online";
  // scaled: the held error history of the shape's offline design (the N = 0 rate problem, du(k-1) = 0,
  // eq. 30 tightened). Measured on hil-step.yaml (docs/constrained.md): 1 m diverges, 0.1 m settles.
  Eigen::Vector4d terminal_design_error{-0.1, 0.0, 0.0, 0.0};
  static constexpr double kBoundedPolytopeScale = 0.01;
};

// The actuator bounds the constrained LMIs impose, on du = u - u_trim, per channel [delta_f, delta_c].
struct LmiInputBounds {
  struct Channel {
    bool travel = false;
    double lo = 0.0, hi = 0.0;  // travel_min - u_trim <= du <= travel_max - u_trim (lo < 0 < hi)
    bool rate = false;
    double step = 0.0;  // rate_max T: |du(k) - du(k-1)| <= step
    // The terminal law's bound |du| <= terminal: min(-lo, hi) with travel, step / 2 with rate (so
    // that two successive terminal-law moves differ by <= step), the smaller when both are on.
    double terminal() const;
    // The bounds for the history divided by `scale` (the normalised online problem): lo, hi and
    // step divided by scale, each clamped to at most kMaxNormalised in size. A bound 100 times the
    // history's norm does not bind, and as the error goes to 0 the unclamped ones grow without
    // limit (F_0 entries of 1e8 and more cost the IPM 40-50 iterations); the clamped bounds are
    // inside the real ones, so what they certify the real bounds keep.
    Channel normalised(double scale) const;
  };
  static constexpr double kMaxNormalised = 100.0;
  std::array<Channel, 2> channel;
  bool any() const { return channel[0].travel || channel[0].rate || channel[1].travel || channel[1].rate; }
  // The smallest rate step and the smallest travel side min(-lo, hi) over the channels that have
  // them (infinity where none has): the rate form's terminal bounds.
  double minStep() const;
  double minTravel() const;
};
// The bounds of ctx.limits (the scenario's actuator section) around u_trim; std::invalid_argument
// when the trim is not strictly inside a travel range (no move keeps it).
LmiInputBounds lmiInputBounds(const ControllerContext& ctx);

// Reads mpc.horizon and the mpc.lmi section (all keys optional; documented in docs/controller.md)
// with scv::common::ConfigReader: unknown keys / bad values -> ConfigError naming file, key, line.
LmiControllerConfig parseLmiControllerConfig(const YAML::Node& mpc, const std::string& file);

// The delay reduction (docs/controller.md, choice 8): Cd (the model's, or [1 0 0 0; 0 -1/V 1 0])
// with every Ad_i = Adr_i Cd, or Cd = I4 and Adr_i = Ad_i when some Ad_i does not factor through it
// to 1e-6 relative (the as-printed variant).
struct DelayReduction {
  Eigen::MatrixXd Cd;
  std::vector<Eigen::MatrixXd> Adr;
};
DelayReduction delayReduction(const scv::model::DiscreteDelayModel& model, double V);

// The terminal law and certificate data recovered from one SDP solution.
struct LmiSolution {
  Eigen::VectorXd U;  // 2N stacked du(k+i)
  double lambda1 = 0.0, lambda2 = 0.0;
  std::vector<Eigen::Matrix4d> Q;   // one (common) or one per vertex
  std::vector<Eigen::MatrixXd> Kd;  // r x r, r = rows of the delay map (2 with the Cd reduction)
  std::vector<Eigen::Matrix4d> P;   // lambda2 Q^-1
  std::vector<Eigen::MatrixXd> Pd;  // lambda2 Kd^-1 (reduced, r x r)
  Eigen::Matrix<double, 2, 4> K1 = Eigen::Matrix<double, 2, 4>::Zero();
  Eigen::Matrix<double, 2, 4> K2 = Eigen::Matrix<double, 2, 4>::Zero();  // K2~ Cd
  bool finite() const;
};

// Builds the online SDP of one step for given error history; reusable across steps (the structure
// is built once, only F_0 changes with the state).
class LmiOnlineProblem {
 public:
  // kPaper: the paper's LMIs (12 for N = 3). kSplit (lyapunov "common" only, std::invalid_argument
  // otherwise): eq. 30's four blocks replaced by the exact Schur split (choice 18): per vertex i
  //   [S - M, W'; W, D] >= 0 (one block)  and  [M, G_i'; G_i, Q] >= 0,
  //   S = blkdiag(Q, Kd~), G_i = [A_i Q + B Y1, Adr_i Kd~ + B Y2], D = blkdiag(lambda2 I6, Kd~),
  //   W = [Rbar^1/2 Y1, Rbar^1/2 Y2; Qbar^1/2 Q, 0; Cd Q, 0],
  // with the paper's variables first (same indices) and M last. Its projection on the paper's
  // variables is the paper's feasible set, so the optimum and extract() are the same.
  enum class Eq30Form { kPaper, kSplit };
  // bounds: the actuator bounds (none: the paper's problem). With bounds, per channel: travel and
  // rate of every free move as 2x2 blocks [h, du - m; du - m, h] >= 0 (|du - m| <= h), and the
  // terminal law's bound [b^2 + s, c'[Y1 Y2]; *, blkdiag(Q, Kd~)] >= 0 (|du| <= b on the terminal
  // set while s = 0), with a slack s >= 0 of weight cfg.slack_weight (docs/constrained.md).
  LmiOnlineProblem(const scv::model::DiscreteDelayModel& model, const LmiControllerConfig& cfg, double V,
                   Eq30Form eq30 = Eq30Form::kPaper, const LmiInputBounds& bounds = {});

  int horizon() const { return N_; }
  int delay() const { return d_; }
  int numVertices() const { return static_cast<int>(A_.size()); }
  int numLmis() const { return static_cast<int>(sdp_.blockSizes().size()); }
  int numDecisionVariables() const { return m_dec_; }
  // Eq30Form::kSplit: the variables are the paper's (numPaperVariables(), same indices) followed
  // by the symmetric (4 + r) x (4 + r) M; kPaper: numPaperVariables() == numDecisionVariables().
  bool eq30Split() const { return split_; }
  int numPaperVariables() const { return m_paper_; }
  // Cd actually used (the model's, or I4 when some Ad_i does not factor through it).
  const Eigen::MatrixXd& delayMap() const { return Cd_; }

  // e0 = e(k); past[j-1] = e(k-j), j = 1..d. With bounds: du_prev = the previously commanded
  // u - u_trim, and the problem is for the history divided by `scale` (normalization()): the
  // bounds' constants are divided by scale (the moves) and scale^2 (the terminal bound).
  scv::sdp::SdpProblem build(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                             const Eigen::Vector2d& du_prev = Eigen::Vector2d::Zero(), double scale = 1.0) const;
  bool constrained() const { return bounds_.any(); }
  const LmiInputBounds& bounds() const { return bounds_; }
  // The terminal-bound slacks s_c of a solution x (0 where the channel has no bound).
  Eigen::Vector2d slack(const Eigen::VectorXd& x) const;

  LmiSolution extract(const Eigen::VectorXd& x) const;

  // The problem is homogeneous in the error history: for (e(k), ..., e(k-d)) -> s (e(k), ...) the
  // feasible set maps by U -> s U and (lambda1, lambda2, Q, Kd~, Y1, Y2, E1, E2) -> s^2 (...)
  // (each LMI by a congruence), so P, Pd~, K1, K2 are unchanged and the optimum scales by s^2.
  // The controller solves the problem for the history divided by normalization() (the largest
  // |diag(state_scale) e(k-j)|, j = 0..d; 1 for a zero history): every step's SDP then has data
  // of the same size, so the previous step's iterate is a good starting point; the stopping
  // criterion stays that of the unnormalised problem (docs/controller.md, choice 15).
  double normalization(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past) const;
  // A solution x for the history e -> the corresponding solution for s e: U * s, all others * s^2.
  Eigen::VectorXd scaleSolution(const Eigen::VectorXd& x, double s) const;
  // A recession direction of build()'s feasible set at an interior point x (a point of any
  // history's problem): d = x with the moves U set to 0. Every variable but U enters the LMIs
  // only through blocks where d's share is positive semidefinite: lambda1 the corner of eq. 27
  // ([lambda1, 0; 0, 0]), Q and Kd~ the diagonal of eq. 28 ([0, 0; 0, blkdiag(Q, Kd~, ...)]),
  // and eq. 30 (and its split) is homogeneous in them (its share is its own slack at x, > 0). So
  // x + a d stays feasible for a >= 0 and becomes feasible for the next step's data for a large
  // enough: the IPM's feasibility restoration of the warm start (scv::sdp::WarmStart::ray,
  // choice 15). Not for buildTieBreak()'s problems (the extra t is not covered), nor with bounds
  // (their constants are data).
  Eigen::VectorXd recessionDirection(const Eigen::VectorXd& x) const;

  // The tie-broken problem of `online` (a problem built by build()): the same LMIs and objective
  // plus weight * t with [t, v'; v, lambda2 I] >= 0 (t >= |v|^2 / lambda2), v = (Q, Kd~, Y1, Y2[,
  // E1, E2]) in the LMIs' coordinates (Frobenius norm). One extra variable t (the last); the first
  // numDecisionVariables() entries of its solution are a point of `online`. Homogeneous in the
  // history like build() (t scales by s^2), so the normalised problem maps back exactly.
  scv::sdp::SdpProblem buildTieBreak(const scv::sdp::SdpProblem& online, double weight) const;
  int lambda2Index() const { return lambda2_; }

  // Independent a posteriori checks by direct matrix computation (not from the solver's slack):
  struct Certificate {
    double stage_cost_margin = 0.0;  // min over vertices of lambda1 - predicted stage cost
    double terminal_margin = 0.0;    // min over vertices of lambda2 - V(k+N)
    double decrease_max_eig = 0.0;   // max over vertices of lambda_max(Delta V + stage cost form)
    double decrease_scale = 0.0;     // |P| + |Pd| + |Qbar| + |K|^2|Rbar|, for relative tolerances
    // With bounds (inf without): min over channels, moves and vertices of the distance of each
    // move to its travel and rate bounds (< 0: violated), and of b - max |c' K zeta| over the
    // terminal set {zeta' blkdiag(Q, Kd~)^-1 zeta <= 1} (the terminal law's bound, < 0: violated).
    double move_bound_margin = std::numeric_limits<double>::infinity();
    double terminal_bound_margin = std::numeric_limits<double>::infinity();
  };
  Certificate certify(const LmiSolution& s, const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                      const Eigen::Vector2d& du_prev = Eigen::Vector2d::Zero()) const;

  // Predicted errors e(k+1..k+N) at one vertex for the moves U (for tests and certificates).
  std::vector<Eigen::Vector4d> predict(int vertex, const Eigen::VectorXd& U, const Eigen::Vector4d& e0,
                                       const std::vector<Eigen::Vector4d>& past) const;

 private:
  int N_, d_;
  bool vertex_lyapunov_;
  Eigen::Matrix4d Qbar_;
  Eigen::Matrix2d Rbar_;
  std::vector<Eigen::Matrix4d> A_, Ad_;
  std::vector<Eigen::MatrixXd> Adr_;  // Ad_i = Adr_i Cd
  Eigen::Matrix<double, 4, 2> B_;
  Eigen::MatrixXd Cd_;
  Eigen::Vector4d S_ = Eigen::Vector4d::Ones();
  // variable layout
  int m_dec_ = 0, m_par_ = 0, m_paper_ = 0;
  bool split_ = false;
  scv::sdp::SymMatrixVar Mv_;  // the eq. 30 split's unknown (split_ only)
  int u_first_ = -1, lambda1_ = -1, lambda2_ = -1;
  std::vector<scv::sdp::SymMatrixVar> Qv_, Kdv_;
  scv::sdp::MatrixVar Y1_, Y2_, E1_, E2_;
  bool has_slack_ = false;
  scv::sdp::ParametricSdp sdp_;  // the structure; build() sets the data
  // bounds: their parameters (after the known states), per channel
  LmiInputBounds bounds_;
  int p_travel_h_[2] = {-1, -1}, p_travel_m_[2] = {-1, -1}, p_rate_h_[2] = {-1, -1}, p_prev_[2] = {-1, -1};
  int p_term_[2] = {-1, -1};
  int slack_[2] = {-1, -1};
};

class LmiController : public Controller {
 public:
  enum class Kind { kFcv, kOrdinary, kSfc };
  LmiController(Kind kind, const ControllerContext& ctx, const LmiControllerConfig& cfg);
  ~LmiController() override;
  std::string name() const override;
  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  double wallClockBudgetMs() const override { return cfg_.time_budget_ms > 0.0 ? cfg_.time_budget_ms : 0.0; }

  // Diagnostics (for scvbench sdp export, tests and benchmarks).
  const LmiOnlineProblem& problem() const { return *problem_; }  // the paper's LMIs (lastSdp(), export)
  // The problem the online solve uses: problem() or, with the eq. 30 split, its split form (the
  // same optimum; its extra variables M come after problem()'s).
  const LmiOnlineProblem& solvedProblem() const { return split_problem_ ? *split_problem_ : *problem_; }
  // Built on demand from the last step's history (building it every step cost ~10 us of the
  // step's budget; only export, tests and benchmarks read it).
  const std::optional<scv::sdp::SdpProblem>& lastSdp() const;
  // x: a point of lastSdp() (the paper's variables, mapped back from the normalised problem; the
  // split's M is dropped); Z, Y: those of the problem solved (normalised, solvedProblem()).
  // iterations and timings: of the step's solves (a failed warm solve and its cold retry summed).
  const scv::sdp::SolverResult& lastResult() const { return last_result_; }
  const std::optional<LmiSolution>& lastSolution() const { return last_solution_; }
  const LmiInputBounds& bounds() const { return bounds_; }
  // The rate form's problem (when a rate limit is on), else nullptr.
  const LmiRateProblem* rateProblem() const { return rate_problem_.get(); }
  // mpc.lmi.terminal: scaled: the construction's certificate of the offline shape (lambda2 = 1):
  // min over the vertices of lambda_min(F_i) / ||F_i||_2 of the eq. 30 blocks (>= kShapeTolerance,
  // or the constructor throws). 0 with terminal: online.
  double shapeDecreaseMargin() const { return shape_margin_; }
  static constexpr double kShapeTolerance = 1e-12;
  // scaled: the offline design's eq. 30 tightened to F_i >= m D_i (LmiRateProblem's decrease_margin).
  static constexpr double kShapeDesignMargin = 1e-3;
  bool hasCertifiedLaw() const { return has_certified_; }
  const Eigen::Matrix<double, 2, 4>& certifiedK1() const { return K1c_; }
  const Eigen::Matrix<double, 2, 4>& certifiedK2() const { return K2c_; }
  // The current error history used by the last step (e(k), e(k-1), ..., e(k-d)).
  std::vector<Eigen::Vector4d> lastHistory() const { return {hist_.begin(), hist_.end()}; }

 private:
  Eigen::Vector2d terminalLaw(const Eigen::Vector4d& e0, const Eigen::Vector4d& ed) const;
  // The solution x of p relaxes a terminal bound (its slack is above the interior point's).
  bool relaxed(const LmiOnlineProblem& p, const Eigen::VectorXd& x) const;
  // u clipped to the travel range and to the rate bound around the previous command.
  Eigen::Vector2d clipToBounds(const Eigen::Vector2d& u) const;

  Kind kind_;
  ControllerContext ctx_;
  LmiControllerConfig cfg_;
  LmiInputBounds bounds_;  // empty with constraints "off" or no limits
  bool offline_relaxed_ = false;
  double shape_margin_ = 0.0;
  // Rate form (a rate limit is on): the problem, its fallback law v = Ka [e; du(k-1)] + K2 e(k-d)
  // (the offline design, then the last unrelaxed online law) and one step of it.
  std::unique_ptr<LmiRateProblem> rate_problem_;
  Eigen::Matrix<double, 2, 6> Kac_ = Eigen::Matrix<double, 2, 6>::Zero(), Kao_ = Eigen::Matrix<double, 2, 6>::Zero();
  Eigen::Vector2d stepRate(const Eigen::Vector4d& e, const std::vector<Eigen::Vector4d>& past, double budget_ms,
                           const std::function<double()>& elapsed, ControlOutput& out, ControllerStatus& status);
  void designRate();
  void designPaper();  // the paper form's: the same, for problem_ / solvedProblem()
  // One step's solve of `normalised` into last_result_: from warm_ when `warm` (its ray set by the
  // caller), retried cold when the warm solve fails within the budget, iterations and timings
  // summed; keeps the checkpoint as the next warm start. Returns whether a solve cut by the budget
  // keeps the previous warm start.
  bool solveWarm(const scv::sdp::SdpProblem& normalised, bool warm, const std::function<double()>& budget_left);
  Eigen::VectorXd plan_;  // rate form: the last solved plan's moves v(k..k+N-1)
  int plan_next_ = std::numeric_limits<int>::max();
  bool rateRelaxed(const RateSolution& s) const;
  std::unique_ptr<LmiOnlineProblem> problem_;
  std::unique_ptr<LmiOnlineProblem> split_problem_;  // Eq30Form::kSplit (lmi-fcv, common, eq30_split)
  scv::sdp::IpmSolver solver_;
  std::deque<Eigen::Vector4d> hist_;  // front = e(k)
  long steps_seen_ = 0;
  Eigen::Vector2d last_u_;
  bool has_certified_ = false;
  Eigen::Matrix<double, 2, 4> K1c_ = Eigen::Matrix<double, 2, 4>::Zero(), K2c_ = Eigen::Matrix<double, 2, 4>::Zero();
  // the offline design (sfc's law, and the fallback before the first online certificate)
  bool has_offline_ = false;
  Eigen::Matrix<double, 2, 4> K1o_ = Eigen::Matrix<double, 2, 4>::Zero(), K2o_ = Eigen::Matrix<double, 2, 4>::Zero();
  // lastSdp(): built from hist_ (the last solved step's e(k), e(k-1) ..., e(k-d)) when pending
  mutable std::optional<scv::sdp::SdpProblem> last_sdp_;
  mutable bool last_sdp_pending_ = false;
  scv::sdp::SolverResult last_result_;
  std::optional<LmiSolution> last_solution_;
  bool warm_enabled_ = false;  // cfg_.warm_start, for lmi-fcv only
  bool have_warm_ = false;
  scv::sdp::WarmStart warm_;
  // the warm start of the first online step (the online problem at the design error history)
  bool have_initial_warm_ = false;
  scv::sdp::WarmStart initial_warm_;
  static constexpr double kWarmCheckpointGap = 1e-1;
};

}  // namespace scv::control
