#pragma once
// nmpc: nonlinear MPC on the plant's own delay model, solved by Ipopt (docs/nmpc.md).
// Variables U = [du(0); ...; du(N-1)], du = u - u_trim (single shooting: the predicted states are
// functions of U). The prediction integrates the nonlinear right-hand side (the same equations as
// scv::model::VehicleDynamics::rhs, planing force on the state delayed by exactly d periods) by RK4
// with `substeps` steps per control period; the delayed state at substep s of period j is the
// (recorded or predicted) state at substep s of period j - d, and at a substep's midpoint the cubic
// Hermite value of that substep (the plant's own scheme); the planing force's wall switch is smoothed
// over `contact_smoothing` of penetration (docs/nmpc.md). Cost
//   sum_{j=1..N-1} e(k+j)'Q e(k+j) + E(k+N)'P E(k+N) + sum_j du(k+j)'R du(k+j) + rho sum_j |u(k+j) - u(k+j-1)|^2
// with e = x - x_ref, E(k+N) = [e(k+N); ...; e(k+N-d)] and P the DARE solution of the in-cavity
// delay-augmented model (or Q on e(k+N)). Hard bounds from ControllerContext::limits where a limit is on:
//   travel  travel_min <= u(j) <= travel_max,   rate  |u(j) - u(j-1)| <= rate_max T  (u(-1): the last command)
// With a servo lag (ControllerContext::limits.channel[c].time_constant_s = tau > 0) the input the
// plant sees over period j is the applied deflection y(j) = y(j-1) + a (u(j) - y(j-1)),
// a = 1 - exp(-T/tau): the actuator model's exact update at the bench tick (= T), its travel and rate
// clamps provably inactive for commands within the bounds below (docs/nmpc.md, "Servo lag"); y(-1)
// is the controller's own estimate of the applied deflection (the actuator model run on its past
// commands from trim). tau = 0: y = u, the prediction bit-identical to the lag-free one.
// Fallback (Ipopt failed, over budget, non-finite or out-of-bounds result): the LMI terminal law
// (an internal sfc LmiController) clipped to this step's first-move bounds.
#include <Eigen/Dense>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "scv/control/controller.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/cavity.hpp"
#include "scv/model/dynamics.hpp"
#include "scv/model/planing.hpp"

namespace YAML {
class Node;
}

namespace scv::control {

struct NmpcConfig {
  int horizon = 20;                                  // N (>= d)
  Eigen::Vector4d q_weights{1.0, 0.01, 1.0, 0.001};  // diag Q on [z, w, theta, q]
  Eigen::Vector2d r_weights{0.01, 0.01};             // diag R on du = u - u_trim
  double rate_weight = 0.0;                          // rho on |u(j) - u(j-1)|^2 (j = 0: the last command)
  std::string terminal_weight = "riccati";           // "riccati": DARE P of the in-cavity model; "stage": Q
  int substeps = 4;                                  // RK4 steps per control period
  double contact_smoothing = 0.002;                  // m; > 0 smooths the planing force's wall switch (0: exact)
  std::string hessian = "gauss-newton";              // "gauss-newton" (eval_h) or "limited-memory" (Ipopt L-BFGS)
  double tolerance = 1e-8;                           // Ipopt tol
  double acceptable_tolerance = 1e-3;                // Ipopt acceptable_tol (one such iterate ends the solve)
  std::string mu_strategy = "adaptive";              // Ipopt mu_strategy: "adaptive" or "monotone"
  int max_iterations = 200;                          // Ipopt max_iter; over it: fallback
  double time_budget_ms = 3.0;                       // wall clock per step; 0: none (off in virtual time)
  bool warm_start = true;                            // previous plan shifted (primal) + its multipliers
  std::string timeout_reaction = "iterate";          // on a budget stop: "lmi" (the fallback law) or "iterate"
};

// Reads mpc.nmpc (all keys optional) with scv::common::ConfigReader: unknown keys and bad values ->
// scv::common::ConfigError naming `file`, "mpc.nmpc.<key>" and the line.
NmpcConfig parseNmpcConfig(const YAML::Node& mpc, const std::string& file);

// The plant's right-hand side (corrected variant, nonlinear plant, no external load) on any scalar
// type: double, or Eigen::AutoDiffScalar for exact Jacobians. Equal to VehicleDynamics::rhs to
// round-off for doubles (test NmpcModel.*).
class NmpcRhs {
 public:
  // contact_smoothing > 0: the wall switch smoothed over about that penetration (m); 0: exact.
  explicit NmpcRhs(const scv::model::VehicleParams& p, double contact_smoothing = 0.0);
  template <class S>
  Eigen::Matrix<S, 4, 1> operator()(const Eigen::Matrix<S, 4, 1>& x, const Eigen::Matrix<S, 4, 1>& xd,
                                    const Eigen::Matrix<S, 2, 1>& u) const;
  // f and its Jacobian [df/dx, df/dxd, df/du] (4 x 10), by forward-mode automatic differentiation.
  void jacobian(const scv::model::Vec4& x, const scv::model::Vec4& xd, const scv::model::Vec2& u, scv::model::Vec4& f,
                Eigen::Matrix<double, 4, 10>& J) const;
  // Is the transom on a wall for (x, xd)?
  bool contact(const scv::model::Vec4& x, const scv::model::Vec4& xd) const;

 private:
  double eps_ = 0.0;
  scv::model::PlaningGeometry g_;
  scv::model::RigidBodyMatrices rb_;
  Eigen::Matrix2d M0inv_;
  double V_ = 75.0, L_ = 1.8, norm_ = 1.0;
};

// The prediction over the horizon and its derivatives (single shooting). Period p = 0..d-1 are the
// recorded past periods k-d..k-1, p = d + j the predicted period j; each holds the states at its
// substeps s = 0..S and the right-hand side there (s = S: the left derivative at the period's end).
class NmpcPredictor {
 public:
  struct Period {
    std::vector<scv::model::Vec4> x, f;  // S + 1 each
  };
  NmpcPredictor(const scv::model::VehicleParams& p, double T, int d, int horizon, int substeps,
                double contact_smoothing = 0.0);

  int horizon() const { return N_; }
  int delay() const { return d_; }
  int substeps() const { return S_; }
  const NmpcRhs& rhs() const { return rhs_; }

  // One period from x0 with input u held, the delayed state from the period `delayed` (no derivatives).
  Period simulatePeriod(const scv::model::Vec4& x0, const scv::model::Vec2& u, const Period& delayed) const;
  // A period of constant state x (the bench's history before t = 0: the initial state held, f = 0).
  Period constantPeriod(const scv::model::Vec4& x) const;

  // The servo lag per channel (s; 0: none, the default): the applied deflection becomes a state of
  // the prediction, updated once per period (T) by the actuator model's exact first-order step.
  void setActuatorLag(const scv::model::Vec2& time_constant_s);
  bool hasLag() const { return lag_; }
  // a = 1 - exp(-T / tau) per channel (1 without a lag).
  const scv::model::Vec2& lagGain() const { return lag_a_; }

  // Predicts from x0 (the state at step k) over the horizon with absolute inputs u(j) = u_trim + du(j),
  // the past periods `past` (k-d..k-1, size d). With sensitivities, dx/dU at every substep too.
  // With a lag, y_prev is the deflection applied over the last period (k-1); ignored without one.
  void predict(const scv::model::Vec4& x0, const std::vector<Period>& past, const Eigen::VectorXd& du,
               const scv::model::Vec2& u_trim, bool sensitivities,
               const scv::model::Vec2& y_prev = scv::model::Vec2::Zero());
  // After predict(): the deflection applied over predicted period j (= u(j) without a lag).
  const scv::model::Vec2& applied(int j) const { return ua_[static_cast<std::size_t>(j)]; }
  // After predict(): the state at the start of predicted period j (j = 0..N) and its d/dU (4 x 2N).
  const scv::model::Vec4& state(int j) const;
  const Eigen::Matrix<double, 4, Eigen::Dynamic>& sensitivity(int j) const;
  // Any substep (and the period's end) of the predicted periods on a wall?
  bool anyContact() const;

 private:
  NmpcRhs rhs_;
  double h_ = 0.002;
  int d_ = 3, N_ = 20, S_ = 4;
  std::vector<Period> per_;                               // d + N
  using Sens = Eigen::Matrix<double, 4, Eigen::Dynamic>;  // d/dU, 4 x 2N
  // Sensitivities of x and f at predicted period j, substep s: index j (S + 1) + s.
  std::vector<Sens> sx_, sf_;
  Sens zero_, sm_, sst_, sk_[4];
  bool lag_ = false;
  scv::model::Vec2 lag_a_{1.0, 1.0};
  std::vector<scv::model::Vec2> ua_;                          // applied input per predicted period
  std::vector<Eigen::Matrix<double, 2, Eigen::Dynamic>> sy_;  // d y(j) / d U (with a lag)
};

class NmpcNlp;  // the Ipopt TNLP (nmpc_controller.cpp)

// The Ipopt result of the last step (for tests: KKT residual of the returned point).
struct NmpcSolution {
  int ipopt_status = 0;  // Ipopt::SolverReturn
  int iterations = 0;
  double objective = 0.0;
  Eigen::VectorXd du, z_L, z_U, lambda, g;  // primal, bound multipliers, constraint multipliers and values
  Eigen::VectorXd lb, ub, gl, gu;           // the bounds of the NLP solved (+-2e19: none)
};

class NmpcController : public Controller {
 public:
  NmpcController(const ControllerContext& ctx, const NmpcConfig& cfg = {}, const LmiControllerConfig& fallback = {});
  ~NmpcController() override;
  std::string name() const override { return "nmpc"; }
  ControlOutput step(const ControlInput& in) override;
  void reset() override;
  double wallClockBudgetMs() const override { return cfg_.time_budget_ms; }

  const NmpcConfig& config() const { return cfg_; }
  const NmpcSolution& lastSolution() const { return sol_; }
  // The NLP's cost at du for this step's data and, if asked, its gradient and Gauss-Newton Hessian
  // (tests: the value-only path gives an independent gradient by differences).
  double cost(const Eigen::VectorXd& du, Eigen::VectorXd* grad = nullptr, Eigen::MatrixXd* hess = nullptr);
  // The rate rows of the NLP: (channel, step j >= 1) pairs, the row being du(j) - du(j-1).
  const std::vector<std::array<int, 2>>& rateRows() const { return rate_rows_; }
  const Eigen::MatrixXd& terminalWeight() const { return P_; }
  NmpcPredictor& predictor() { return pred_; }
  const std::vector<NmpcPredictor::Period>& past() const { return past_; }
  const scv::model::Vec4& reference() const { return xref_; }
  const scv::model::Vec4& lastState() const { return x_; }
  // The controller's estimate of the deflection applied over the last period (the actuator model on
  // its own commands from trim; the last command itself without a lag).
  const scv::model::Vec2& appliedEstimate() const { return last_y_; }

 private:
  friend class NmpcNlp;
  void setBounds();
  Eigen::Vector2d clipFirstMove(Eigen::Vector2d du) const;

  ControllerContext ctx_;
  NmpcConfig cfg_;
  double T_ = 0.008;
  int d_ = 3;
  scv::model::Vec2 u_trim_;
  NmpcPredictor pred_;
  Eigen::MatrixXd P_;  // 4 (d + 1) square terminal weight on [e(N); ...; e(N-d)]
  std::vector<std::array<int, 2>> rate_rows_;
  std::unique_ptr<LmiController> fallback_;
  struct Ipopt;
  std::unique_ptr<Ipopt> ipopt_;
  bool dual_warm_ = false;  // warm_start_init_point (the shifted multipliers too)

  // Step data.
  std::vector<NmpcPredictor::Period> past_;  // k-d..k-1
  scv::model::Vec4 x_, xref_;                // this step's state and reference
  scv::model::Vec4 prev_x_;                  // the last step's state (history) ...
  scv::model::Vec2 last_u_;                  // ... and the command applied after it
  scv::model::Vec2 last_y_;                  // the deflection the servo applied over it (estimate)
  scv::model::Vec2 actuatorStep(const scv::model::Vec2& y, const scv::model::Vec2& u) const;
  bool has_prev_ = false;
  long steps_ = 0;
  Eigen::VectorXd lb_, ub_;  // bounds on du this step (+-inf: none)
  Eigen::Vector2d lo0_, hi0_;
  Eigen::VectorXd plan_;  // last solved du (empty: none)
  Eigen::VectorXd plan_zl_, plan_zu_, plan_lambda_;
  NmpcSolution sol_;
};

}  // namespace scv::control
