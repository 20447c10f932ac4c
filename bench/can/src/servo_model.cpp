#include "scv/can/servo_model.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>

#include "scv/can/frame.hpp"

namespace scv::can {

ServoOutput ServoModel::step(double dt, const Eigen::Vector2d& command) {
  ServoOutput out;
  for (int i = 0; i < 2; ++i) {
    double c = command[i];
    if (cfg_.travel_rad > 0 && std::abs(c) > cfg_.travel_rad) {
      c = std::copysign(cfg_.travel_rad, c);
      out.travel_limited[i] = true;
    }
    const double alpha = cfg_.time_constant_s > 0 ? 1.0 - std::exp(-dt / cfg_.time_constant_s) : 1.0;
    double dp = alpha * (c - pos_[i]);
    const double max_dp = cfg_.rate_limit_rad_s * dt;
    if (cfg_.rate_limit_rad_s > 0 && std::abs(dp) > max_dp) {
      dp = std::copysign(max_dp, dp);
      out.rate_limited[i] = true;
    }
    double p = pos_[i] + dp;
    if (cfg_.travel_rad > 0 && std::abs(p) > cfg_.travel_rad) {
      p = std::copysign(cfg_.travel_rad, p);
      out.travel_limited[i] = true;
    }
    pos_[i] = p;
  }
  out.position = pos_;
  return out;
}

ServoConfig parseServoConfig(const YAML::Node& servo, const std::string& file) {
  ServoConfig c;
  if (!servo || servo.IsNull()) return c;
  auto fail = [&](const YAML::Node& at, const std::string& key, const std::string& reason) {
    throw CanConfigError(file, at.Mark().line + 1, key, reason);
  };
  if (!servo.IsMap()) fail(servo, "can.servo", "must be a map");
  for (const auto& kv : servo) {
    const std::string key = kv.first.as<std::string>();
    const std::string dotted = "can.servo." + key;
    double* field = nullptr;
    if (key == "time_constant_s")
      field = &c.time_constant_s;
    else if (key == "rate_limit_rad_s")
      field = &c.rate_limit_rad_s;
    else if (key == "travel_rad")
      field = &c.travel_rad;
    else if (key == "command_timeout_s")
      field = &c.command_timeout_s;
    else if (key == "period_s")
      field = &c.period_s;
    else
      fail(kv.first, dotted,
           "unknown key (valid: time_constant_s, rate_limit_rad_s, travel_rad, command_timeout_s, period_s)");
    double v = 0;
    try {
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      fail(kv.second, dotted, "expected a number");
    }
    if (!std::isfinite(v) || v < 0) fail(kv.second, dotted, "must be a finite number >= 0");
    if (key == "period_s" && v <= 0) fail(kv.second, dotted, "must be > 0");
    *field = v;
  }
  return c;
}

}  // namespace scv::can
