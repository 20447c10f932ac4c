#pragma once
// lmpc: the plain constrained linear MPC (docs/controller.md, "lmpc"). One model vertex (default the
// in-cavity pi1 = pi3 = 0 one), ZOH at the control period, the delay handled by the augmented state
//   X(k) = [e(k); e(k-1); ...; e(k-d)],  X(k+1) = Aa X(k) + Ba du(k),  e = x - x_ref, du = u - u_trim
// (delayAugmentedModel, as the baseline). Over N steps the predictions are eliminated (condensed
// QP, 2N variables U = [du(0); ...; du(N-1)]):
//   min 0.5 U'HU + (F X(k))'U,  H = Gam'Qbar Gam + Rbar,  F = Gam'Qbar Phi
// with the stage cost sum_{j=1..N} e(k+j)'Q e(k+j) + du(k+j-1)'R du(k+j-1) (the terminal state
// weighted by Q or the DARE solution P, `terminal_weight`). Constraints from
// ControllerContext::limits, per channel where the limit is on:
//   travel  travel_min - u_trim <= du(j) <= travel_max - u_trim
//   rate    |du(j) - du(j-1)| <= rate_max T,  du(-1) = the previously commanded input - u_trim
// solved by qp::solve (dense_qp.hpp) warm-started from the previous plan shifted.
#include <Eigen/Dense>
#include <string>

#include "scv/control/baseline.hpp"
#include "scv/control/controller.hpp"
#include "scv/control/dense_qp.hpp"

namespace YAML {
class Node;
}

namespace scv::control {

struct LmpcConfig {
  int horizon = 25;
  Eigen::Vector4d q_weights{10.0, 0.1, 10.0, 0.01};  // diag Q on [z, w, theta, q]
  Eigen::Vector2d r_weights{0.1, 0.1};               // diag R on [delta_f, delta_c]
  std::string terminal_weight = "riccati";           // "riccati": the DARE's P of (Aa, Ba, Q, R); "stage": Q
  int design_vertex = -1;                            // -1: the pi1 = pi3 = 0 vertex
  double time_budget_ms = 2.0;                       // wall clock per step; 0: none (off in virtual time)
  bool warm_start = true;
  double tolerance = 1e-8;
  int max_iterations = 40;
};

// Reads mpc.lmpc (all keys optional) with scv::common::ConfigReader: unknown keys and bad values
// -> scv::common::ConfigError naming `file`, "mpc.lmpc.<key>" and the line.
LmpcConfig parseLmpcConfig(const YAML::Node& mpc, const std::string& file);

class LmpcController : public Controller {
 public:
  LmpcController(const ControllerContext& ctx, const LmpcConfig& cfg = {});
  std::string name() const override { return "lmpc"; }
  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  double wallClockBudgetMs() const override { return cfg_.time_budget_ms; }

  // The QP of the last step (for tests and the benchmark: the same problem for Ipopt) and its result.
  const qp::Problem& lastProblem() const { return qp_; }
  const qp::Result& lastResult() const { return result_; }
  int designVertex() const { return vertex_; }
  const Eigen::MatrixXd& hessian() const { return qp_.H; }

 private:
  // Bounds of this step's QP from the limits and the previously commanded input.
  void setConstraints();
  // The defined reaction when the QP is not solved: the previous plan shifted (trim without one),
  // clipped to this step's first-move bounds (travel and rate).
  Eigen::Vector2d fallbackMove() const;

  scv::model::DiscreteDelayModel model_;
  ActuatorLimits limits_;
  LmpcConfig cfg_;
  int vertex_ = 0;
  double T_ = 0.008;
  Eigen::MatrixXd F_;  // 2N x 4(d+1)
  qp::Problem qp_;
  qp::Result result_;
  Eigen::VectorXd plan_;       // the last solved U (empty before the first solve)
  Eigen::Vector2d lo0_, hi0_;  // first-move bounds on du(0) this step
  DelayHistory hist_;
  Eigen::Vector2d last_u_;  // the previously commanded input (the rate limit's reference)
};

}  // namespace scv::control
