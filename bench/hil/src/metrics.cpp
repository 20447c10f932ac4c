#include "scv/hil/metrics.hpp"

#include <algorithm>
#include <cmath>

namespace scv::hil {

using scv::common::Json;
using scv::control::ControllerStatus;

namespace {
constexpr ControllerStatus kAllStatuses[] = {ControllerStatus::kOk,           ControllerStatus::kFallback,
                                             ControllerStatus::kInfeasible,   ControllerStatus::kTimeout,
                                             ControllerStatus::kInvalidInput, ControllerStatus::kNotReady,
                                             ControllerStatus::kRelaxed,      ControllerStatus::kClipped};
Json opt(const std::optional<double>& v) { return v ? Json(*v) : Json(); }
}  // namespace

std::optional<double> percentile(std::vector<double> values, double p) {
  if (values.empty()) return std::nullopt;
  std::sort(values.begin(), values.end());
  // Nearest rank: the smallest value with at least p % of the values <= it.
  const double rank = std::ceil(p / 100.0 * static_cast<double>(values.size()));
  const std::size_t idx = static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(values.size()))) - 1;
  return values[idx];
}

RunMetrics::RunMetrics(ReferenceSpec reference, double control_period_s, std::optional<Vec2> initial_command)
    : ref_(std::move(reference)), period_s_(control_period_s), prev_command_(initial_command) {}

void RunMetrics::addActuator(long control_step, bool clipped) {
  if (clipped) clipped_steps_.insert(control_step);
}

void RunMetrics::add(const MetricsSample& s) {
  t_.push_back(s.t);
  z_.push_back(s.truth[0]);
  solve_ms_.push_back(s.solve_time_ms);
  const double e = s.truth[0] - s.reference[0];
  sq_err_sum_ += e * e;
  peak_force_ = std::max(peak_force_, std::abs(s.planing_force_N));
  if (s.contact && !in_contact_) ++contacts_;
  in_contact_ = s.contact;
  if (s.deadline_miss) ++deadline_misses_;
  ++status_[static_cast<int>(s.status)];
  for (int c = 0; c < 2; ++c) max_abs_u_[c] = std::max(max_abs_u_[c], std::abs(s.command[c]));
  if (prev_command_) {
    const double dt = period_s_ > 0.0 ? period_s_ : s.t - prev_t_;
    if (dt > 0.0)
      for (int c = 0; c < 2; ++c)
        max_rate_[c] = std::max(max_rate_[c], std::abs(s.command[c] - (*prev_command_)[c]) / dt);
  }
  prev_command_ = s.command;
  prev_t_ = s.t;
}

RunSummary RunMetrics::summary() const {
  RunSummary r;
  const std::size_t n = t_.size();
  r.control_steps = static_cast<long>(n);
  r.deadline_misses = deadline_misses_;
  r.peak_planing_force_N = peak_force_;
  r.wall_contacts = contacts_;
  if (n > 0) r.rms_depth_error_m = std::sqrt(sq_err_sum_ / static_cast<double>(n));
  if (n > 0) {
    r.max_abs_delta_rad = max_abs_u_;
    r.max_abs_delta_rate_rad_s = max_rate_;
  }
  r.actuator_clipped_steps = static_cast<long>(clipped_steps_.size());
  r.solve_time_ms.p50 = percentile(solve_ms_, 50.0);
  r.solve_time_ms.p99 = percentile(solve_ms_, 99.0);
  r.solve_time_ms.max = percentile(solve_ms_, 100.0);
  for (ControllerStatus st : kAllStatuses) {
    auto it = status_.find(static_cast<int>(st));
    r.status_counts[scv::control::toString(st)] = it == status_.end() ? 0 : it->second;
  }

  if (ref_.type == "step" && ref_.amplitude_m != 0.0) {
    const double z_final = ref_.offset_m + ref_.amplitude_m;
    const double band = 0.02 * std::abs(ref_.amplitude_m);
    const double sign = ref_.amplitude_m > 0 ? 1.0 : -1.0;
    // First index at or after the step.
    std::size_t first = 0;
    while (first < n && t_[first] < ref_.start_s) ++first;
    if (first < n) {
      double peak = 0.0;
      for (std::size_t i = first; i < n; ++i) peak = std::max(peak, sign * (z_[i] - z_final));
      r.overshoot_pct = 100.0 * peak / std::abs(ref_.amplitude_m);
      // Walk back from the end while inside the band.
      if (std::abs(z_[n - 1] - z_final) <= band) {
        std::size_t i = n - 1;
        while (i > first && std::abs(z_[i - 1] - z_final) <= band) --i;
        r.settling_time_s = t_[i] - ref_.start_s;
      }
    }
  }
  return r;
}

Json summaryToJson(const RunSummary& s) {
  Json j = Json::object();
  j.set("settling_time_s", opt(s.settling_time_s));
  j.set("overshoot_pct", opt(s.overshoot_pct));
  j.set("peak_planing_force_N", s.peak_planing_force_N);
  j.set("wall_contacts", s.wall_contacts);
  j.set("rms_depth_error_m", opt(s.rms_depth_error_m));
  j.set("control_steps", s.control_steps);
  j.set("deadline_misses", s.deadline_misses);
  Json st = Json::object();
  st.set("p50", opt(s.solve_time_ms.p50));
  st.set("p99", opt(s.solve_time_ms.p99));
  st.set("max", opt(s.solve_time_ms.max));
  j.set("solve_time_ms", st);
  Json counts = Json::object();
  for (ControllerStatus c : kAllStatuses) {
    auto it = s.status_counts.find(scv::control::toString(c));
    counts.set(scv::control::toString(c), it == s.status_counts.end() ? 0L : it->second);
  }
  j.set("controller_status", counts);
  auto pair = [](const std::optional<std::array<double, 2>>& v) {
    if (!v) return Json();
    Json a = Json::array();
    a.push((*v)[0]);
    a.push((*v)[1]);
    return a;
  };
  j.set("max_abs_delta_rad", pair(s.max_abs_delta_rad));
  j.set("max_abs_delta_rate_rad_s", pair(s.max_abs_delta_rate_rad_s));
  j.set("actuator_clipped_steps", s.actuator_clipped_steps);
  return j;
}

}  // namespace scv::hil
