#include "scv/hil/bench_settings.hpp"

#include <algorithm>
#include <iterator>

#include <yaml-cpp/yaml.h>

#include "scv/common/config.hpp"
#include "scv/faults/detector_config.hpp"

namespace scv::hil {

namespace {
BenchSettings read(const YAML::Node& bench, const Scenario& s);
}  // namespace

// s.bench is the scenario file's own node (scv_hil keeps its source marks), so errors name the line.
BenchSettings readBenchSettings(const Scenario& s) { return read(s.bench, s); }

namespace {
BenchSettings read(const YAML::Node& bench, const Scenario& s) {
  scv::common::ConfigReader r(bench, s.file, "bench");
  BenchSettings b;
  if (r.has("domain")) {
    int d = r.integer("domain");
    if (d < 0 || d > 232) r.fail("domain", "must be in 0..232");
    b.domain = d;
  }
  b.startup_timeout_s = r.positive("startup_timeout_s", b.startup_timeout_s);
  b.tick_timeout_s = r.positive("tick_timeout_s", b.tick_timeout_s);
  b.shutdown_grace_s = r.positive("shutdown_grace_s", b.shutdown_grace_s);
  b.liveliness_timeout_s = r.positive("liveliness_timeout_s", b.liveliness_timeout_s);
  b.max_recording_mb = r.positive("max_recording_mb", b.max_recording_mb);
  if (r.has("max_deadline_misses")) {
    const int n = r.integer("max_deadline_misses");
    if (n < 0) r.fail("max_deadline_misses", "must be >= 0");
    b.max_deadline_misses = n;
  }
  if (r.has("realtime_priority")) {
    b.realtime_priority = r.integer("realtime_priority");
    // 99 is left to the kernel's own threads (watchdogs, migration)
    if (b.realtime_priority < 0 || b.realtime_priority > 98)
      r.fail("realtime_priority", "must be 0 (off) or a SCHED_FIFO priority 1..98");
  }
  if (r.has("test_crash")) {
    auto c = r.child("test_crash");
    b.test_crash_service =
        c.choice("service", std::nullopt, std::vector<std::string>(std::begin(kServiceNames), std::end(kServiceNames)));
    b.test_crash_at_tick = c.integer("at_tick", 0);
    if (b.test_crash_at_tick < 0) c.fail("at_tick", "must be >= 0");
  }
  {
    scv::common::ConfigReader v = r.child("validation");
    b.validation = scv::faults::readSampleValidatorConfig(v);
    scv::common::ConfigReader f = r.child("failsafe");
    b.failsafe_trim_given = f.has("trim_rad");
    b.failsafe = scv::faults::readCommandWatchdogConfig(f, s.control_period_s, b.failsafe.trim_rad);
    scv::common::ConfigReader t = r.child("tracking");
    b.tracking = scv::faults::readActuatorTrackingConfig(t);
    scv::common::ConfigReader res = r.child("residual");
    b.residual = scv::faults::readResidualMonitorConfig(res);
  }
  r.skip("network");   // the supervisor's (scv/supervisor/placement.hpp): where the participants talk
  r.skip("security");  // the supervisor's (scv/supervisor/security.hpp): the DDS Security keystore
  r.rejectUnknown();
  return b;
}
}  // namespace

}  // namespace scv::hil
