#pragma once
// Controller seam: the mpc service feeds a Controller one validated state per control period and
// publishes what it returns. Controllers know nothing of DDS.
#include <Eigen/Dense>
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "scv/model/discrete_model.hpp"
#include "scv/model/params.hpp"

namespace YAML {
class Node;
}

namespace scv::control {

// Why the command has the value it has; published in the control command and counted in
// summary.json. Values are part of the IDL contract (ControlCommand.status): append only.
enum class ControllerStatus : int {
  kOk = 0,            // optimal solution of this step applied
  kFallback = 1,      // solve failed / infeasible / over budget: last certified terminal law applied
  kInfeasible = 2,    // (reported with kFallback semantics by controllers that have no fallback)
  kTimeout = 3,       // solve exceeded its time budget (fallback applied)
  kInvalidInput = 4,  // state rejected (NaN/out of range): last good command held
  kNotReady = 5,      // not enough history yet (first d steps): trim + terminal law
  // The constrained LMI problem had no point with the terminal law inside the actuator bounds at
  // this state: those bounds were relaxed by a penalised slack. The applied move is still inside
  // the bounds (they are hard on the free moves); the step's certificate does not cover them.
  kRelaxed = 6,
  // The law's command was outside the actuator bounds and was clipped to them (the controller
  // clips, so the actuator never has to): the step's certificate does not cover the bounds.
  kClipped = 7,
};
const char* toString(ControllerStatus s);

struct ControlInput {
  long step = 0;                                      // control step index k
  double t = 0.0;                                     // bench time, s
  scv::model::Vec4 x = scv::model::Vec4::Zero();      // state estimate [z, w, theta, q]
  scv::model::Vec4 x_ref = scv::model::Vec4::Zero();  // reference state
  // Real time: wall-clock ms left until the command must be out (the mpc service's window before
  // the gateway applies it); 0: no such limit (virtual time, offline use). A controller with a
  // wall-clock budget uses the smaller of the two.
  double time_left_ms = 0.0;
};

struct ControlOutput {
  scv::model::Vec2 u = scv::model::Vec2::Zero();  // absolute deflections [delta_f, delta_c], rad
  ControllerStatus status = ControllerStatus::kOk;
  double solve_time_ms = 0.0;  // wall time spent in step() (not deterministic; recorded apart)
  int iterations = 0;          // solver iterations (0 for non-iterative controllers)
  double cost_bound = 0.0;     // e.g. lambda1 + lambda2 for the LMI controllers, 0 otherwise
};

class Controller {
 public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  // One control period. Must never return NaN/Inf in u.
  virtual ControlOutput step(const ControlInput& in) = 0;
  virtual void reset() = 0;
  // The wall-clock time one step may spend before it gives up and falls back (ms; 0: none, the step
  // runs to its own end, and its result does not depend on the machine's speed or load).
  virtual double wallClockBudgetMs() const { return 0.0; }
};

// How the caller runs the controller (passed by makeController to the controller it builds).
struct ControllerOptions {
  // Bench time is virtual (lockstep DDS bench, in-process loop): it does not wait on the wall
  // clock, so a wall-clock budget would only make the results depend on machine load and break
  // byte-identical reruns. Controllers with a budget switch it off (wallClockBudgetMs() == 0).
  // false (real time): the budget applies as configured.
  bool virtual_time = false;
};

// The actuators' limits as the scenario's actuator: section states them (absolute deflections, the
// trim included), per channel [delta_f, delta_c]. A controller that respects limits reads them here,
// so that the scenario stays their one source of truth; a limit that is off does not constrain.
struct ActuatorLimits {
  struct Channel {
    bool travel_limit = false;
    double travel_min_rad = -0.5;
    double travel_max_rad = 0.5;
    bool rate_limit = false;
    double rate_max_rad_s = 10.0;  // > 0; bounds |u(k) - u(k-1)| / T of the commanded input
    double time_constant_s = 0.0;  // the servo's first-order lag (0: none); informs, does not bound
  };
  std::array<Channel, 2> channel;
};

// Everything a controller may be designed from.
struct ControllerContext {
  scv::model::DiscreteDelayModel model;  // discretised at the control period
  double V = 75.0;                       // forward speed, m/s (for Cd and references)
  ActuatorLimits limits;                 // default: no limits (a model-only context)
  // The vehicle the plant integrates (a controller built on the nonlinear model reads it; the
  // linear ones use `model`, discretised from it).
  scv::model::VehicleParams params;
};

// Builds the controller named by mpc.controller ("baseline", "lmi-fcv", "lmi-ordinary", "sfc", "lmpc", "nmpc").
// `mpc` is the scenario's mpc: section (already validated). Throws std::invalid_argument with the
// list of valid names for an unknown one.
std::unique_ptr<Controller> makeController(const std::string& name, const YAML::Node& mpc, const ControllerContext& ctx,
                                           const ControllerOptions& options = {});
std::vector<std::string> controllerNames();

}  // namespace scv::control
