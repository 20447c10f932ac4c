#include "scv/hil/actuator_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace scv::hil {
namespace {

void checkChannel(int channel, const ActuatorChannelConfig& c) {
  if (channel < 0 || channel > 1) throw std::out_of_range("actuator channel out of range");
  const std::string n = kActuatorChannelNames[channel];
  if (!std::isfinite(c.travel_min_rad) || !std::isfinite(c.travel_max_rad) || !(c.travel_min_rad < c.travel_max_rad))
    throw std::invalid_argument("actuator " + n + ": travel_min_rad must be < travel_max_rad (both finite)");
  if (!(c.rate_max_rad_s > 0.0) || !std::isfinite(c.rate_max_rad_s))
    throw std::invalid_argument("actuator " + n + ": rate_max_rad_s must be finite and > 0");
  if (!(c.time_constant_s >= 0.0) || !std::isfinite(c.time_constant_s))
    throw std::invalid_argument("actuator " + n + ": time_constant_s must be finite and >= 0");
}

}  // namespace

ActuatorModel::ActuatorModel(ActuatorConfig config, const Vec2& initial) : config_(config) {
  for (int i = 0; i < 2; ++i) checkChannel(i, config_.channel[i]);
  reset(initial);
}

void ActuatorModel::reset(const Vec2& applied) {
  if (!applied.allFinite()) throw std::invalid_argument("actuator initial position must be finite");
  applied_ = applied;
}

void ActuatorModel::setChannelConfig(int channel, const ActuatorChannelConfig& cfg) {
  checkChannel(channel, cfg);
  config_.channel[channel] = cfg;
}

ActuatorOutput ActuatorModel::step(double dt, const Vec2& commanded) {
  if (!(dt > 0.0) || !std::isfinite(dt)) throw std::invalid_argument("actuator step: dt must be finite and > 0");
  ActuatorOutput out;
  for (int i = 0; i < 2; ++i) {
    const ActuatorChannelConfig& c = config_.channel[i];
    double y = applied_[i];
    if (!std::isfinite(commanded[i])) {
      // Defined safe behaviour for a corrupt command: hold the position, flag it.
      out.travel_saturated[i] = true;
    } else if (!c.stuck) {
      double target = commanded[i];
      if (c.travel_limit) {
        if (target < c.travel_min_rad || target > c.travel_max_rad) out.travel_saturated[i] = true;
        target = std::clamp(target, c.travel_min_rad, c.travel_max_rad);
      }
      // Without a lag the target is reached exactly (no y + (target - y) rounding).
      double next = c.time_constant_s > 0.0 ? y - std::expm1(-dt / c.time_constant_s) * (target - y) : target;
      if (c.rate_limit) {
        const double max_delta = c.rate_max_rad_s * dt;
        if (std::abs(next - y) > max_delta) {
          next = y + std::copysign(max_delta, next - y);
          out.rate_saturated[i] = true;
        }
      }
      y = next;
      // A travel range reduced at run time pulls a position outside it back in.
      if (c.travel_limit) y = std::clamp(y, c.travel_min_rad, c.travel_max_rad);
    }
    applied_[i] = y;
  }
  out.applied = applied_;
  return out;
}

}  // namespace scv::hil
