#pragma once
// The baseline controller: delay-aware discrete LQR with trim feed-forward.
// Design model: the ZOH model x(k+1) = A x(k) + Ad x(k-d) + B u(k) + G at one polytope vertex
// (default the nominal pi = 0 one, i.e. inside the cavity), written on the delay-augmented state
//   X(k) = [x(k); x(k-1); ...; x(k-d)]  (4 (d + 1) states),
//   X(k+1) = Aa X(k) + Ba (u(k) - u_trim)   (G is cancelled by the trim: B u_trim + G = 0).
// The gain K solves the discrete algebraic Riccati equation (iterated to convergence at
// construction; std::runtime_error if it does not converge) for the weights Q on x(k) (the delayed
// states are not weighted) and R on u:
//   u(k) = u_trim - K (X(k) - X_ref(k)),   X_ref(k) = [r(k); r(k-1); ...; r(k-d)].
// Until d past states have been seen the history is padded with the first one (status kNotReady).
// A state with a non-finite entry is rejected: the last command is held, status kInvalidInput, and
// the history repeats the last valid state so that the delay alignment stays intact.
//
// Saturation-aware design (mpc.baseline.saturation; on by default when the scenario's actuator
// section limits travel or rate): the design state is extended by the servo's position y(k-1) and
// the previous command c(k-1) (minus trim), the input is the increment v(k) = c(k) - c(k-1):
//   y(k) = a y(k-1) + (1 - a) c(k)  (a = e^(-T / time_constant_s), 0 without a lag),
//   x(k+1) = A x(k) + Ad x(k-d) + B y(k),   cost x'Qx + c(k-1)'R c(k-1) + v'Sv,
//   c(k) = clip(c(k-1) - K [X(k) - X_ref(k); y(k-1) - u_trim; c(k-1) - u_trim]),
// clip: rate first (|c(k) - c(k-1)| <= rate_max T), then travel. The clipped command is what the
// controller remembers as c(k) and feeds its servo prediction y(k) with (the anti-windup of a law
// with input memory). A first-order lag keeps |y(k) - y(k-1)| <= max |c(j) - c(j-1)|, so the
// actuator model never has to clip a command of this controller (from trim, inside the travel).
#include <Eigen/Dense>
#include <chrono>
#include <deque>
#include <string>

#include "scv/control/controller.hpp"

namespace YAML {
class Node;
}

namespace scv::control {

struct BaselineConfig {
  Eigen::Vector4d q_weights{1.0, 0.01, 1.0, 0.001};  // diag Q on [z, w, theta, q]
  Eigen::Vector2d r_weights{1.0, 1.0};               // diag R on [delta_f, delta_c]
  int design_vertex = -1;                            // index into model.vertices; -1 = the vertex with pi1 = pi3 = 0
  int riccati_max_iterations = 200000;
  double riccati_tolerance = 1e-11;  // relative change of P between iterations
  // Saturation awareness (mpc.baseline.saturation): kAuto = on when the context's actuator limits
  // have a travel or rate limit on any channel, kOn / kOff force it. On: the command is clipped to
  // the travel range and to |u(k) - u(k-1)| <= rate_max T against the previous (clipped) command,
  // and the clipped command is what the controller remembers. Off: the unconstrained LQR law.
  enum class Saturation { kAuto, kOn, kOff };
  Saturation saturation = Saturation::kAuto;
  // The saturation-aware design's weights: diag Q on x(k) (q_weights is the unconstrained design's;
  // pitch is weighted more so that the slower, rate-limited response keeps the tail off the cavity
  // wall) and diag S on the command's increment u(k) - u(k-1) (> 0); r_weights weighs u - u_trim
  // in both designs.
  Eigen::Vector4d saturation_q_weights{1.0, 0.1, 10.0, 0.01};
  Eigen::Vector2d rate_weights{30.0, 30.0};
};

// Reads mpc.baseline (all keys optional) with scv::common::ConfigReader: unknown keys and bad
// values -> scv::common::ConfigError naming `file`, "mpc.baseline.<key>" and the line.
BaselineConfig parseBaselineConfig(const YAML::Node& mpc, const std::string& file);

struct RiccatiSolution {
  Eigen::MatrixXd P;  // stabilising solution of the DARE
  Eigen::MatrixXd K;  // u = -K x
  int iterations = 0;
  double residual = 0.0;  // max |DARE(P)| entry, relative to max |P|
};
// Discrete algebraic Riccati equation P = Q + A'PA - A'PB (R + B'PB)^-1 B'PA by fixed-point
// iteration from P = Q; throws std::runtime_error naming the iteration count if it does not converge.
RiccatiSolution solveDiscreteRiccati(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                                     const Eigen::MatrixXd& R, int max_iterations = 200000, double tolerance = 1e-11);

// The delay-augmented pair (Aa, Ba) of one vertex of the model (see above).
void delayAugmentedModel(const scv::model::DiscreteDelayModel& m, int vertex, Eigen::MatrixXd& Aa, Eigen::MatrixXd& Ba);

// The vertex a single-model design uses: `requested` if >= 0 (std::invalid_argument if out of
// range), else the pi1 = pi3 = 0 one. `who` names the controller and its key in the messages.
int designVertexIndex(const scv::model::DiscreteDelayModel& m, int requested, const std::string& who);

// The wall time of one step() from construction to done(out), stored in out.solve_time_ms.
class StepTimer {
 public:
  ControlOutput& done(ControlOutput& out) const {
    out.solve_time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0_).count();
    return out;
  }

 private:
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// The augmented state's history X(k) - X_ref(k) = [x(k) - r(k); ...; x(k-d) - r(k-d)], newest first.
// The first state pads the history (exact when the plant's history is held at its initial state);
// a rejected sample repeats the last valid one, so that the delay alignment stays intact.
class DelayHistory {
 public:
  explicit DelayHistory(int d) : slots_(static_cast<std::size_t>(d) + 1) {}
  void clear();
  void push(const Eigen::Vector4d& x, const Eigen::Vector4d& r);
  void repeatLast();  // no-op before the first push
  // A controller's step input: pushed if its state and reference are finite (true); otherwise
  // rejected (false): the last sample repeated, out.u = last_u, status kInvalidInput.
  bool accept(const ControlInput& in, const Eigen::Vector2d& last_u, ControlOutput& out);
  Eigen::VectorXd error() const;  // 4 (d + 1)
  // Fewer than d + 1 states seen (the history is still padded).
  bool padded() const { return pushed_ < static_cast<long>(slots_); }

 private:
  std::size_t slots_;
  std::deque<Eigen::Vector4d> x_, r_;
  long pushed_ = 0;
};

class BaselineController : public Controller {
 public:
  BaselineController(const ControllerContext& ctx, const BaselineConfig& cfg = {});
  std::string name() const override { return "baseline"; }
  ControlOutput step(const ControlInput& in) override;
  void reset() override;

  const Eigen::MatrixXd& gain() const { return K_; }  // 2 x 4 (d + 1)
  const Eigen::MatrixXd& augmentedA() const { return Aa_; }
  const Eigen::MatrixXd& augmentedB() const { return Ba_; }
  const RiccatiSolution& riccati() const { return ric_; }
  int designVertex() const { return vertex_; }
  // The command is clipped to the actuator limits (the saturation setting resolved against them).
  bool saturationAware() const { return saturation_aware_; }
  // u clipped per channel to [last - rate_max T, last + rate_max T] (rate limit on) and then to
  // the travel range (travel limit on), last being the previous command (trim before the first).
  Eigen::Vector2d clipToLimits(const Eigen::Vector2d& u) const;

 private:
  scv::model::DiscreteDelayModel model_;
  BaselineConfig cfg_;
  int vertex_ = 0;
  Eigen::MatrixXd Aa_, Ba_, K_;
  RiccatiSolution ric_;
  DelayHistory hist_;
  Eigen::Vector2d last_u_;
  ActuatorLimits limits_;
  bool saturation_aware_ = false;
  Eigen::Vector2d lag_pole_ = Eigen::Vector2d::Zero();  // per channel exp(-T / time_constant_s), 0 without a lag
  Eigen::Vector2d applied_;                             // the actuator position the design predicts, y(k-1)
};

}  // namespace scv::control
