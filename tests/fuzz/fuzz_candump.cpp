// candump logs as `scvbench replay LOG` reads them (readCanLog). Documented error:
// scv::can::CanConfigError. What is accepted must format back to a line that parses to the same
// entry (the bench writes its can.log with formatLogLine).
#include <cstdint>
#include <string>

#include "fuzz_support.hpp"
#include "scv/can/candump_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const scv::fuzz::Input raw = scv::fuzz::input(data, size);
  static scv::fuzz::ScratchFile file(".log");
  const std::string& path = file.write(raw.bytes);
  std::vector<scv::can::LogEntry> log;
  try {
    log = scv::can::readCanLog(path);
  } catch (const scv::can::CanConfigError&) {
    return 0;
  }
  scv::fuzz::accepted(raw);
  for (const auto& e : log) {
    if (e.frame.dlc > (e.frame.fd ? 64 : 8)) scv::fuzz::broken("accepted dlc " + std::to_string(e.frame.dlc));
    const std::string line = scv::can::formatLogLine(e);
    scv::can::LogEntry back;
    try {
      back = scv::can::parseLogLine(line, "<formatted>");
    } catch (const scv::can::CanConfigError& err) {
      scv::fuzz::broken("parseLogLine refuses formatLogLine's '" + line + "': " + err.what());
    }
    if (back.timeUs() != e.timeUs() || back.iface != e.iface || scv::can::formatLogLine(back) != line)
      scv::fuzz::broken("formatLogLine then parseLogLine gives another entry: '" + line + "'");
  }
  return 0;
}
