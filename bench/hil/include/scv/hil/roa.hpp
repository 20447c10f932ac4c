#pragma once
// `scvbench roa`: the region of attraction of a controller along the depth-step axis, i.e. the
// largest step amplitude it settles, found per direction by a coarse scan and a bisection over
// reference.amplitude_m on the in-process loop (the same loop as `scvbench closed-loop`).
//
// "Settles" (settleCriterion): the run completes (no exception), settling_time_s is not null and
// <= the settle limit, no control step has status invalid_input, and the run's metrics are finite
// (rms depth error, peak planing force, max |delta|).
//
// The search (findLargestPassing) assumes that the predicate is monotone in the amplitude (passes
// up to some A*, fails beyond). It first scans amplitudes max/scan_points, 2 max/scan_points, ...,
// max and stops at the first failure F (the largest passing scan point before it is L, 0 if none);
// then it bisects [L, F] until F - L <= resolution and reports L. A non-monotone predicate can pass
// again beyond F: the scan's first failure is reported beside the result so that this shows.
// Directions: `down` is a positive step (z grows: deeper), `up` a negative one; gravity makes them
// asymmetric, so both are searched and reported (amplitudes as magnitudes).
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "scv/common/json.hpp"
#include "scv/hil/metrics.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::hil {

struct RoaProbe {
  double amplitude_m = 0.0;  // magnitude
  bool pass = false;
  std::string phase;  // "scan" or "bisect"
  std::optional<double> settling_time_s;
  std::string reason;  // why it failed (empty when it passed)
};

struct RoaSearch {
  double largest_pass_m = 0.0;                 // L: 0 if even the smallest probe failed
  std::optional<double> smallest_fail_m;       // F after the bisection; null if max passed
  std::optional<double> first_scan_failure_m;  // the coarse scan's first failure; null if none
  std::vector<RoaProbe> probes;                // in the order run
};

// The generic search (see above) over a predicate that fills a probe (pass, settling, reason).
// Throws std::invalid_argument if max <= 0, resolution <= 0 or scan_points < 1.
RoaSearch findLargestPassing(const std::function<void(RoaProbe&)>& probe, double max_amplitude_m, double resolution_m,
                             int scan_points = 10);

struct RoaOptions {
  std::vector<std::string> controllers;  // mpc.controller values
  std::vector<std::string> sets;         // --set overrides, applied before the controller and the amplitude
  double max_amplitude_m = 5.0;
  double resolution_m = 0.01;
  std::optional<double> settle_limit_s;  // default: defaultSettleLimit(scenario)
  int scan_points = 10;
};

// 0.8 duration_s: the last fifth of the run must be inside the 2 % band.
double defaultSettleLimit(const Scenario& s);

// One probe's verdict on a finished loop (summary) by the criterion above; reason names the first
// failed condition.
bool settleCriterion(const RunSummary& s, double settle_limit_s, std::string* reason);

struct RoaResult {
  std::string scenario;
  double settle_limit_s = 0.0;
  RoaOptions options;
  struct PerController {
    std::string controller;
    RoaSearch down, up;
  };
  std::vector<PerController> controllers;
};

// Loads the scenario (scenario_path with options.sets, then mpc.controller and
// reference.amplitude_m per probe) and searches both directions for every controller. Bad input
// (scenario errors, a non-step reference, an unknown controller) throws scv::common::ConfigError
// / std::invalid_argument before the first run. on_probe (optional) sees every probe as it ends.
RoaResult runRoa(const std::string& scenario_path, const RoaOptions& options,
                 const std::function<void(const std::string& controller, const std::string& direction,
                                          const RoaProbe&)>& on_probe = {});

scv::common::Json roaToJson(const RoaResult& r);
std::string roaMarkdown(const RoaResult& r);

}  // namespace scv::hil
