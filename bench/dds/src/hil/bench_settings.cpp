#include "scv/dds/bench_settings.hpp"

#include <algorithm>
#include <iterator>

#include "scv/common/config.hpp"

namespace scv::dds {

BenchSettings readBenchSettings(const scv::hil::Scenario& s) {
  scv::common::ConfigReader r(s.bench, s.file, "bench");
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
  if (r.has("test_crash")) {
    auto c = r.child("test_crash");
    b.test_crash_service = c.choice("service", std::nullopt,
                                    std::vector<std::string>(std::begin(kServiceNames), std::end(kServiceNames)));
    b.test_crash_at_tick = c.integer("at_tick", 0);
    if (b.test_crash_at_tick < 0) c.fail("at_tick", "must be >= 0");
  }
  r.rejectUnknown();
  return b;
}

}  // namespace scv::dds
