#pragma once
// The fin servo the emulator (services/fin-servo) stands in for: per channel, a first-order lag
// towards the command, a rate limit on the position, and travel limits; commands beyond the travel
// are clamped first. Exact discretisation of the lag for a step of dt with the command held:
//   p+ = p + (1 - exp(-dt / tau)) (c - p),  then |p+ - p| <= rate * dt,  then |p+| <= travel.
// tau = 0 makes the lag transparent; rate = 0 / travel = 0 disable those limits.
#include <Eigen/Dense>
#include <array>

namespace YAML {
class Node;
}

namespace scv::can {

struct ServoConfig {
  double time_constant_s = 0.02;   // lag tau per channel
  double rate_limit_rad_s = 6.0;   // |dp/dt| max (0: none)
  double travel_rad = 0.5;         // |p| max (0: none)
  double command_timeout_s = 0.1;  // no valid command for this long: CmdTimeout, position held
  double period_s = 0.008;         // real-time mode: step and feedback period; lockstep: dt per command
};
// The scenario's can.servo: section (keys as the fields above). Throws CanConfigError
// "FILE:LINE: can.servo.KEY: ..." for unknown/ill-typed/negative values.
ServoConfig parseServoConfig(const YAML::Node& servo, const std::string& file);

struct ServoOutput {
  Eigen::Vector2d position = Eigen::Vector2d::Zero();
  std::array<bool, 2> travel_limited{false, false};
  std::array<bool, 2> rate_limited{false, false};
};

class ServoModel {
 public:
  explicit ServoModel(const ServoConfig& cfg) : cfg_(cfg) {}
  ServoOutput step(double dt, const Eigen::Vector2d& command);
  const Eigen::Vector2d& position() const { return pos_; }

 private:
  ServoConfig cfg_;
  Eigen::Vector2d pos_ = Eigen::Vector2d::Zero();
};

}  // namespace scv::can
