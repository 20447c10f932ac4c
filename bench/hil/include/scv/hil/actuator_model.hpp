#pragma once
// Fin/cavitator actuator model, per channel, one step of dt with the command held:
//   1. travel limit on the command: c = clamp(commanded, travel_min_rad, travel_max_rad)
//   2. first-order lag (exact for a held input): y+ = y + (1 - exp(-dt / time_constant_s)) (c - y)
//      (time_constant_s = 0: y+ = c)
//   3. rate limit: |y+ - y| <= rate_max_rad_s * dt
//   4. with the travel limit on, the position is clamped to the travel range (a range reduced at run
//      time acts as a hard stop).
// A stuck channel keeps its position. Non-finite commands are ignored (position held) and reported
// as travel-saturated so that they show up in the recording. The paper scenarios disable the limits
// and the lag.
#include <array>

#include "scv/hil/types.hpp"

namespace scv::hil {

struct ActuatorChannelConfig {
  bool travel_limit = false;
  double travel_min_rad = -0.5;
  double travel_max_rad = 0.5;
  bool rate_limit = false;
  double rate_max_rad_s = 10.0;  // > 0
  double time_constant_s = 0.0;  // first-order lag; 0 = none
  bool stuck = false;            // fault: the channel does not move
};

struct ActuatorConfig {
  std::array<ActuatorChannelConfig, 2> channel;  // indexed by ActuatorChannel (fin, cavitator)
};

struct ActuatorOutput {
  Vec2 applied = Vec2::Zero();             // rad, absolute
  std::array<bool, 2> travel_saturated{};  // command outside travel (or not finite)
  std::array<bool, 2> rate_saturated{};    // rate limit active in this step
};

class ActuatorModel {
 public:
  // initial: the applied deflections before the first step (the bench starts at trim).
  explicit ActuatorModel(ActuatorConfig config, const Vec2& initial = Vec2::Zero());
  ActuatorOutput step(double dt, const Vec2& commanded);
  const Vec2& applied() const { return applied_; }
  void reset(const Vec2& applied);
  // Run-time limits (fault injection: reduced rate/travel, stuck fin).
  void setChannelConfig(int channel, const ActuatorChannelConfig& cfg);
  const ActuatorConfig& config() const { return config_; }

 private:
  ActuatorConfig config_;
  Vec2 applied_;
};

}  // namespace scv::hil
