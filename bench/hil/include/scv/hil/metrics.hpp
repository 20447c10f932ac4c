#pragma once
// Run metrics, fed once per control step, producing the summary.json fields.
//   settling_time_s   step reference only: first time, measured from the step time, after which
//                     |z - z_final| <= 2 % |amplitude| for every remaining control step (z_final =
//                     offset + amplitude); null if the last sample is outside the band, if there
//                     is no sample after the step, or for a non-step reference.
//   overshoot_pct     step reference only: 100 * max(0, max over t >= t0 of s (z - z_final)) /
//                     |amplitude|, with s the sign of the step; null for non-step references.
//   peak_planing_force_N  max |F_plane| over the run.
//   wall_contacts     number of transitions from inside the cavity to contact (a contact in the
//                     first step counts as one).
//   rms_depth_error_m sqrt(mean (z - z_r)^2) over all control steps.
//   control_steps, deadline_misses, solve_time_ms {p50, p99, max} (nearest-rank percentiles; null
//                     when no step was recorded), controller status counts (by toString name).
//   max_abs_delta_rad [fin, cavitator] max |u| of the commanded (absolute) deflections over the
//                     control steps; null with no control step.
//   max_abs_delta_rate_rad_s  [fin, cavitator] max |u(k) - u(k-1)| / T over consecutive control
//                     steps of the commanded input (u(-1): the initial command, the trim the
//                     actuator starts at, when given; T: the control period, when given, else the
//                     time between the two steps); null with no control step.
//   actuator_clipped_steps  control steps in which the actuator model clipped travel or rate on any
//                     channel (its travel_saturated / rate_saturated flags, on any bench tick of
//                     the step), fed by addActuator().
#include <array>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scv/common/json.hpp"
#include "scv/control/controller.hpp"
#include "scv/hil/reference.hpp"
#include "scv/hil/types.hpp"

namespace scv::hil {

struct MetricsSample {
  double t = 0.0;                 // bench time of the control step, s
  Vec4 truth = Vec4::Zero();      // plant state at t
  Vec4 reference = Vec4::Zero();  // r(t)
  double planing_force_N = 0.0;
  bool contact = false;
  scv::control::ControllerStatus status = scv::control::ControllerStatus::kOk;
  double solve_time_ms = 0.0;
  bool deadline_miss = false;
  Vec2 command = Vec2::Zero();  // the commanded [delta_f, delta_c], rad (absolute)
};

struct SolveTimeStats {
  std::optional<double> p50, p99, max;
};

struct RunSummary {
  std::optional<double> settling_time_s;
  std::optional<double> overshoot_pct;
  double peak_planing_force_N = 0.0;
  long wall_contacts = 0;
  std::optional<double> rms_depth_error_m;  // null with no control step
  long control_steps = 0;
  long deadline_misses = 0;
  SolveTimeStats solve_time_ms;
  std::map<std::string, long> status_counts;                      // every ControllerStatus name, 0 if never seen
  std::optional<std::array<double, 2>> max_abs_delta_rad;         // [fin, cavitator]; null with no step
  std::optional<std::array<double, 2>> max_abs_delta_rate_rad_s;  // [fin, cavitator]; null with no step
  long actuator_clipped_steps = 0;
};

class RunMetrics {
 public:
  // control_period_s > 0: the T of the command rate (else the time between consecutive samples);
  // initial_command: u(-1), the command before the first control step (else the rate starts at
  // the second step).
  explicit RunMetrics(ReferenceSpec reference, double control_period_s = 0.0,
                      std::optional<Vec2> initial_command = std::nullopt);
  void add(const MetricsSample& s);
  // One actuator step of the control step `control_step` (= bench tick / sensor_decimation): clipped
  // = the actuator's travel_saturated or rate_saturated on any channel. A control step counts once.
  void addActuator(long control_step, bool clipped);
  RunSummary summary() const;
  long steps() const { return static_cast<long>(t_.size()); }

 private:
  ReferenceSpec ref_;
  std::vector<double> t_, z_;
  std::vector<double> solve_ms_;
  double sq_err_sum_ = 0.0;
  double peak_force_ = 0.0;
  long contacts_ = 0;
  bool in_contact_ = false;
  long deadline_misses_ = 0;
  std::map<int, long> status_;
  double period_s_ = 0.0;
  std::optional<Vec2> prev_command_;
  double prev_t_ = 0.0;
  std::array<double, 2> max_abs_u_{}, max_rate_{};
  std::set<long> clipped_steps_;
};

// The metric fields of summary.json, in this order: settling_time_s, overshoot_pct,
// peak_planing_force_N, wall_contacts, rms_depth_error_m, control_steps, deadline_misses,
// solve_time_ms {p50, p99, max}, controller_status {name: count}, max_abs_delta_rad [f, c],
// max_abs_delta_rate_rad_s [f, c], actuator_clipped_steps. Nulls for absent values.
// The caller adds its own fields (e.g. "scenario", "mode", "config") to the returned object.
scv::common::Json summaryToJson(const RunSummary& s);

// Nearest-rank percentile (p in (0, 100]) of unsorted values; nullopt when empty.
std::optional<double> percentile(std::vector<double> values, double p);

}  // namespace scv::hil
