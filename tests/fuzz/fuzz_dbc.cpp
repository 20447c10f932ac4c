// DBC files as `scvbench can --dbc F` and the gateway load them (loadDbc). Documented error:
// scv::can::CanConfigError. What is accepted must describe signals that fit their frames.
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "scv/can/dbc.hpp"
#include "scv/can/frame.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const scv::fuzz::Input raw = scv::fuzz::input(data, size);
  static scv::fuzz::ScratchFile file(".dbc");
  const std::string& path = file.write(raw.bytes);
  scv::can::Dbc dbc;
  try {
    dbc = scv::can::loadDbc(path);
  } catch (const scv::can::CanConfigError&) {
    return 0;
  }
  scv::fuzz::accepted(raw);
  for (const auto& m : dbc.messages) {
    if (m.dlc < 0 || m.dlc > 8) scv::fuzz::broken("accepted dlc " + std::to_string(m.dlc));
    for (const auto& s : m.signals)
      if (s.length < 1 || s.length > 64 || s.start_bit < 0 || s.start_bit > 63 || s.factor == 0.0)
        scv::fuzz::broken("accepted signal " + s.name + " of " + m.name);
  }
  return 0;
}
