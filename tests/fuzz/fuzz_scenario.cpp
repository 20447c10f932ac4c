// Scenario files as `scvbench run/closed-loop SCENARIO --set k=v` load them: the bytes are the
// file, the overrides follow a "--set" line (fuzz_support.hpp). The loader's only documented error
// is scv::common::ConfigError; what it accepts must respect the limits it checks (recordings within
// bench.max_recording_mb, an lmi-fcv horizon within mpc.lmi.max_horizon), as the run relies on them.
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "scv/common/config.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/scenario.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static scv::fuzz::ScratchFile file(".yaml");
  const scv::fuzz::Input raw = scv::fuzz::input(data, size);
  const scv::fuzz::DocumentWithOverrides in = scv::fuzz::splitOverrides(raw.bytes);
  const std::string& path = file.write(in.document);
  try {
    const scv::hil::Scenario s = scv::hil::loadScenario(path, in.overrides);
    scv::fuzz::accepted(raw);
    const scv::hil::BenchSettings bench = scv::hil::readBenchSettings(s);
    // The loader's own estimate (~1 KiB per bench tick), with a margin for its rounding.
    const double recording_mb = static_cast<double>(s.ticks()) / 1024.0;
    if (!(recording_mb <= bench.max_recording_mb + 1.0))
      scv::fuzz::broken("accepted " + std::to_string(s.ticks()) + " ticks, beyond bench.max_recording_mb");
    if (s.ticks() < 1) scv::fuzz::broken("accepted a run of no tick");
    if (s.controllerName() == "lmi-fcv") {
      const int horizon = s.mpc["horizon"].as<int>();
      const YAML::Node lmi = s.mpc["lmi"];
      const int max_horizon = lmi && lmi.IsMap() && lmi["max_horizon"] ? lmi["max_horizon"].as<int>() : 10;
      if (horizon > max_horizon) scv::fuzz::broken("accepted lmi-fcv horizon " + std::to_string(horizon));
    }
  } catch (const scv::common::ConfigError&) {
  }
  return 0;
}
