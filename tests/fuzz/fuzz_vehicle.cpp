// The vehicle config as `scvbench simulate --config F --set k=v` and the scenarios' base file load
// it: the bytes are the file, the overrides follow a "--set" line (fuzz_support.hpp). Documented
// error: scv::common::ConfigError. What the loader accepts must pass validateVehicleParams (the
// checks of a programmatically built parameter set), so that both say the same.
#include <cstdint>
#include <stdexcept>
#include <string>

#include "fuzz_support.hpp"
#include "scv/common/config.hpp"
#include "scv/model/params.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  static scv::fuzz::ScratchFile file(".yaml");
  const scv::fuzz::Input raw = scv::fuzz::input(data, size);
  const scv::fuzz::DocumentWithOverrides in = scv::fuzz::splitOverrides(raw.bytes);
  const std::string& path = file.write(in.document);
  scv::model::VehicleParams p;
  try {
    p = scv::model::loadVehicleParams(path, in.overrides);
  } catch (const scv::common::ConfigError&) {
    return 0;
  }
  scv::fuzz::accepted(raw);
  try {
    scv::model::validateVehicleParams(p);
  } catch (const std::invalid_argument& e) {
    scv::fuzz::broken(std::string("loaded, but validateVehicleParams refuses: ") + e.what());
  }
  return 0;
}
