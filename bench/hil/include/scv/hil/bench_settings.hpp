#pragma once
// The scenario's `bench:` section: execution settings of the DDS bench, validated strictly
// (unknown or ill-typed keys -> scv::common::ConfigError with file, key and line).
//   bench:
//     domain: 17               # DDS domain id (0..232); default: a free one (--domain overrides)
//     startup_timeout_s: 20    # services must be up and matched within this
//     tick_timeout_s: 5        # lockstep: a tick not answered within this fails the run
//     shutdown_grace_s: 3      # SIGTERM -> SIGKILL delay when stopping the services
//     liveliness_timeout_s: 2  # a heartbeat not alive this long fails the run (hung service)
//     realtime_priority: 0     # real time: > 0 runs the supervisor and every service at SCHED_FIFO
//                              # with this priority (1..98); 0: ordinary scheduling (SCHED_OTHER)
//     max_recording_mb: 1024   # a duration_s whose recordings would be larger is refused
//     max_deadline_misses: 10  # more real-time deadline misses fail the run (default: no budget)
//     test_crash: {service: mpc, at_tick: 40}   # TEST ONLY: that service SIGKILLs itself there
//     network: {...}           # interfaces and discovery: read by the supervisor (docs/deploy.md)
//     security: {dir: DIR}     # DDS Security keystore: read by the supervisor (docs/security.md)
//   and the detectors' settings (scv/faults/detector_config.hpp, docs/faults.md), applied by the mpc
//   (validation, residual) and the actuator gateway (failsafe, tracking):
//     validation: {bounds: {z: [lo, hi], ...}, hold_max_s: 0.04, max_age_s: 0, frozen_samples: 0}
//     failsafe: {mode: hold | trim, timeout_periods: 2, trim_rad: [delta_f, delta_c]}
//     tracking: {tolerance_rad: 0.01, persist_s: 0.05}
//     residual: {threshold: {z: 0.002, w: 0.04, theta: 0.002, q: 0.1}, persist_samples: 3}
#include <optional>
#include <string>

#include "scv/faults/detectors.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::hil {

struct BenchSettings {
  std::optional<int> domain;
  double startup_timeout_s = 20.0;
  double tick_timeout_s = 5.0;
  double shutdown_grace_s = 3.0;
  double liveliness_timeout_s = 2.0;
  // Real time only (lockstep ignores it: virtual time). The supervisor switches itself to
  // SCHED_FIFO at this priority before it creates anything, so its DDS threads and the four
  // service processes (and their threads) inherit it: on a loaded machine their wake-ups and DDS
  // hops then preempt ordinary processes (docs/performance.md "Bench (DDS)"). 0: off.
  int realtime_priority = 0;
  // Bounds the run's recordings: a duration whose CSVs would pass it (about 1 KiB per bench tick)
  // is refused when the scenario is loaded (loadScenario), before anything runs.
  double max_recording_mb = 1024.0;
  // The run's deadline-miss budget: more misses fail it (summary.json verdict "failed", exit 1);
  // nullopt (the default): misses only make it "degraded".
  std::optional<long> max_deadline_misses;
  std::string test_crash_service;  // empty: none
  long test_crash_at_tick = -1;
  // detectors (defaults: their config structs)
  scv::faults::SampleValidatorConfig validation;
  scv::faults::CommandWatchdogConfig failsafe;  // period_s = the scenario's control_period_s
  bool failsafe_trim_given = false;             // false: trim_rad is the model's u*, filled in by the gateway
  scv::faults::ActuatorTrackingConfig tracking;
  scv::faults::ResidualMonitorConfig residual;
};

BenchSettings readBenchSettings(const Scenario& s);

// The four services, in data-flow order.
inline constexpr const char* kServiceNames[4] = {"plant", "sensor-emulator", "mpc", "actuator-gateway"};

}  // namespace scv::hil
