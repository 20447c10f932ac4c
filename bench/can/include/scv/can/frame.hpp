#pragma once
// A classic CAN frame as the bench handles it, independent of the SocketCAN struct (so the codec,
// the log format and the tests need no kernel headers).
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace scv::can {

struct CanFrame {
  uint32_t id = 0;        // 11-bit (standard) or 29-bit (extended) identifier, flags stripped
  bool extended = false;  // 29-bit identifier
  bool rtr = false;       // remote transmission request (no data)
  uint8_t dlc = 0;        // 0..8
  std::array<uint8_t, 8> data{};

  bool operator==(const CanFrame& o) const {
    if (id != o.id || extended != o.extended || rtr != o.rtr || dlc != o.dlc) return false;
    for (int i = 0; i < dlc && i < 8; ++i)
      if (data[i] != o.data[i]) return false;
    return true;
  }
};

// Bad configuration (scenario can: section, DBC file, command-line option). The message names the
// file, the key or line, and what was wrong; the CLI turns it into exit code 2.
class CanConfigError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;  // free-form: DBC file:line, command-line options
  // A scenario key: what() = "FILE:LINE: KEY: REASON" ("FILE: KEY: REASON" when line is 0, unknown).
  CanConfigError(std::string file_, int line_, std::string key_, std::string reason_)
      : std::invalid_argument(format(file_, line_, key_, reason_)),
        file(std::move(file_)),
        key(std::move(key_)),
        reason(std::move(reason_)),
        line(line_) {}
  std::string file, key, reason;  // empty for free-form errors
  int line = 0;

 private:
  static std::string format(const std::string& file, int line, const std::string& key, const std::string& reason) {
    std::string s = file;
    if (line > 0) s.append(":").append(std::to_string(line));
    s.append(": ").append(key).append(": ").append(reason);
    return s;
  }
};

}  // namespace scv::can
