#pragma once
// candump's log format (candump -l / -L, read by canplayer and python-can):
//   (1700000000.123456) vcan0 110#0102030405060708
// one frame per line; ids of 3 hex digits are standard, 8 digits extended (an error frame when
// CAN_ERR_FLAG 0x20000000 is set: 20000080#...); "R" after '#' is an RTR; "##<flags>" a CAN FD
// frame; "_<dlc>" after 8 data bytes a raw DLC of 9..15. candump's "DROPCOUNT: ..." lines and
// '#' comments are skipped; anything else that is not a frame line is an error.
#include <cstdio>
#include <string>
#include <vector>

#include "scv/can/frame.hpp"

namespace scv::can {

struct LogEntry {
  int64_t sec = 0;   // timestamp: seconds ...
  int64_t usec = 0;  // ... and microseconds, as written (kept exact, no float rounding)
  std::string iface;
  CanFrame frame;
  double time() const { return static_cast<double>(sec) + 1e-6 * static_cast<double>(usec); }
  int64_t timeUs() const { return sec * 1000000 + usec; }
};

std::string formatFrame(const CanFrame& f);    // "110#0102..." (candump's ID#DATA)
std::string formatLogLine(const LogEntry& e);  // "(sec.usec) iface ID#DATA"
// Throws CanConfigError "FILE:LINE: ..." for a malformed line.
CanFrame parseFrame(const std::string& text, const std::string& where);
LogEntry parseLogLine(const std::string& line, const std::string& where);
// What readCanLog skipped.
struct CanLogInfo {
  uint64_t dropcount_lines = 0;  // candump's "DROPCOUNT: dropped N CAN frames on 'IF' socket ..."
  uint64_t dropped_frames = 0;   // the sum of their N
  uint64_t comment_lines = 0;    // lines starting with '#'
};
bool isDropCountLine(const std::string& line);
// Blank, comment and DROPCOUNT lines are skipped; any malformed line throws (naming file and line).
std::vector<LogEntry> readCanLog(const std::string& path, CanLogInfo* info = nullptr);

// Appends frames to a log file; flushed after every frame so that a killed process leaves a
// complete log (a frame every 8 ms makes this cheap).
class CanLogWriter {
 public:
  CanLogWriter() = default;
  explicit CanLogWriter(const std::string& path);  // throws std::runtime_error if it cannot open
  ~CanLogWriter();
  CanLogWriter(const CanLogWriter&) = delete;
  CanLogWriter& operator=(const CanLogWriter&) = delete;
  bool isOpen() const { return file_ != nullptr; }
  // Stamped with the current wall-clock time (CLOCK_REALTIME), as candump does.
  void write(const std::string& iface, const CanFrame& frame);
  // Stamped with a given CLOCK_REALTIME time (a received frame's kernel or hardware stamp).
  void write(const std::string& iface, const CanFrame& frame, int64_t sec, int64_t nsec);
  void write(const LogEntry& entry);
  // candump -l's line for frames the kernel dropped on the socket (frames > 0; total: since open).
  void writeDropCount(const std::string& iface, uint64_t frames, uint64_t total);

 private:
  std::FILE* file_ = nullptr;
};

}  // namespace scv::can
