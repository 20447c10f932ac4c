#include "scv/can/candump_log.hpp"

#include <cctype>
#include <ctime>
#include <fstream>
#include <istream>
#include <stdexcept>

#include "scv/can/parse_number.hpp"

namespace scv::can {

namespace {

const char* kHex = "0123456789ABCDEF";
constexpr uint32_t kCanErrFlag = 0x20000000U;  // CAN_ERR_FLAG
constexpr uint32_t kCanErrMask = 0x1FFFFFFFU;  // CAN_ERR_MASK

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

[[noreturn]] void bad(const std::string& where, const std::string& what) { throw CanConfigError(where + ": " + what); }

// std::getline with a cap: false at the end of the stream, throws past max_bytes (a stream without
// newlines, /dev/zero or a binary file, would otherwise be read into memory whole).
bool readLine(std::istream& in, std::string& line, std::size_t max_bytes, const std::string& where) {
  line.clear();
  std::streambuf* sb = in.rdbuf();
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) return !line.empty();
    if (c == '\n') return true;
    if (line.size() >= max_bytes)
      bad(where, "line longer than " + std::to_string(max_bytes) + " bytes (not a candump log?)");
    line.push_back(static_cast<char>(c));
  }
}

}  // namespace

std::string formatFrame(const CanFrame& f) {
  // As can-utils' snprintf_canframe (lib.c): error frames with CAN_ERR_FLAG in an 8-digit id,
  // "##<flags>" for CAN FD, "R[<len>[_<dlc>]]" for RTR, "_<dlc>" after 8 data bytes with a raw DLC.
  std::string s;
  const uint32_t id = f.error ? (f.id & kCanErrMask) | kCanErrFlag : f.id;
  const int digits = f.extended || f.error ? 8 : 3;
  for (int i = digits - 1; i >= 0; --i) s += kHex[(id >> (4 * i)) & 0xF];
  s += '#';
  if (f.fd) {
    s += '#';
    s += kHex[f.fd_flags & 0xF];
  } else if (f.rtr) {
    s += 'R';
    if (f.dlc > 0 && f.dlc <= 8) s += static_cast<char>('0' + f.dlc);  // candump writes R<len> for len > 0
    if (f.dlc == 8 && f.len8_dlc > 8 && f.len8_dlc <= 15) s.append("_").push_back(kHex[f.len8_dlc]);
    return s;
  }
  const int max = f.fd ? 64 : 8;
  for (int i = 0; i < f.dlc && i < max; ++i) {
    s += kHex[f.data[i] >> 4];
    s += kHex[f.data[i] & 0xF];
  }
  if (!f.fd && f.dlc == 8 && f.len8_dlc > 8 && f.len8_dlc <= 15) s.append("_").push_back(kHex[f.len8_dlc]);
  return s;
}

std::string formatLogLine(const LogEntry& e) {
  char ts[48];
  std::snprintf(ts, sizeof ts, "(%lld.%06lld) ", static_cast<long long>(e.sec), static_cast<long long>(e.usec));
  return ts + e.iface + " " + formatFrame(e.frame);
}

CanFrame parseFrame(const std::string& text, const std::string& where) {
  // The forms can-utils' parse_canframe (lib.c) accepts, as canplayer and cansend read them:
  //   <id>#<data>[_<dlc>]   <id>#R[<len>[_<dlc>]]   <id>##<flags><data>   (data bytes may be '.'-separated)
  // with <id> 3 hex digits (standard), or 8 (extended; an error frame when CAN_ERR_FLAG is set).
  const size_t hash = text.find('#');
  if (hash == std::string::npos) bad(where, "frame '" + text + "' has no '#'");
  const std::string id = text.substr(0, hash);
  std::string data = text.substr(hash + 1);
  CanFrame f;
  if (id.size() != 3 && id.size() != 8)
    bad(where, "frame id '" + id + "' must have 3 (standard) or 8 (extended) hex digits");
  uint32_t v = 0;
  for (char c : id) {
    const int h = hexValue(c);
    if (h < 0) bad(where, "frame id '" + id + "' is not hex");
    v = (v << 4) | static_cast<uint32_t>(h);
  }
  if (id.size() == 8 && (v & kCanErrFlag)) {
    // candump writes error frames as 8 digits with CAN_ERR_FLAG (0x20000000) set: 20000080#...
    if (v & ~(kCanErrFlag | kCanErrMask)) bad(where, "error frame id '" + id + "' has bits beyond CAN_ERR_MASK");
    f.error = true;
    f.id = v & kCanErrMask;
  } else {
    f.extended = id.size() == 8;
    if (f.extended) {
      if (v > 0x1FFFFFFF) bad(where, "extended id '" + id + "' exceeds 29 bits");
    } else if (v > 0x7FF) {
      bad(where, "standard id '" + id + "' exceeds 11 bits");
    }
    f.id = v;
  }
  auto rawDlc = [&](const std::string& suffix) {
    // "_<dlc>": a classic frame of 8 bytes sent with a raw DLC of 9..15 (len8_dlc)
    if (suffix.size() != 2 || suffix[0] != '_') bad(where, "frame '" + text + "': bad DLC suffix '" + suffix + "'");
    const int d = hexValue(suffix[1]);
    if (d < 9 || d > 15) bad(where, "frame '" + text + "': raw DLC '" + suffix.substr(1) + "' must be 9..F");
    return static_cast<uint8_t>(d);
  };
  if (!data.empty() && data[0] == '#') {
    if (f.error) bad(where, "error frame '" + text + "' cannot be CAN FD");
    if (data.size() < 2 || hexValue(data[1]) < 0)
      bad(where, "CAN FD frame '" + text + "' needs a flags digit after '##'");
    f.fd = true;
    f.fd_flags = static_cast<uint8_t>(hexValue(data[1]));
    data = data.substr(2);
  } else if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    if (f.error) bad(where, "error frame '" + text + "' cannot be an RTR");
    f.rtr = true;
    if (data.size() >= 2) {
      if (data[1] < '0' || data[1] > '8') bad(where, "bad RTR frame '" + text + "'");
      f.dlc = static_cast<uint8_t>(data[1] - '0');
      if (data.size() > 2) {
        if (f.dlc != 8) bad(where, "bad RTR frame '" + text + "' (a raw DLC needs length 8)");
        f.len8_dlc = rawDlc(data.substr(2));
      }
    }
    return f;
  }
  std::string hex;
  const size_t us = f.fd ? std::string::npos : data.find('_');
  const std::string body = data.substr(0, us);
  for (char c : body)
    if (c != '.') hex += c;  // cansend accepts '.' separators between bytes
  if (hex.size() % 2 != 0) bad(where, "frame data '" + data + "' has an odd number of hex digits");
  const size_t max = f.fd ? 64 : 8;
  if (hex.size() > 2 * max)
    bad(where, "frame data '" + data + "' longer than " + std::to_string(max) + " bytes" +
                   (f.fd ? "" : " (CAN FD frames are written '##<flags><data>')"));
  f.dlc = static_cast<uint8_t>(hex.size() / 2);  // FD: any 0..64, as canplayer (drivers pad to a DLC length)
  for (size_t i = 0; i < f.dlc; ++i) {
    const int hi = hexValue(hex[2 * i]), lo = hexValue(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) bad(where, "frame data '" + data + "' is not hex");
    f.data[i] = static_cast<uint8_t>(hi << 4 | lo);
  }
  if (us != std::string::npos) {
    if (f.dlc != 8) bad(where, "frame '" + text + "': a raw DLC suffix needs 8 data bytes");
    f.len8_dlc = rawDlc(data.substr(us));
  }
  return f;
}

LogEntry parseLogLine(const std::string& line, const std::string& where) {
  // (sec.usec) iface ID#DATA [trailing flags such as candump's " R"/" T" direction markers]
  LogEntry e;
  size_t i = 0;
  while (i < line.size() && std::isspace(static_cast<unsigned char>(line[i]))) ++i;
  if (i >= line.size() || line[i] != '(') bad(where, "expected '(seconds.microseconds)' at the start of the line");
  const size_t close = line.find(')', i);
  if (close == std::string::npos) bad(where, "unterminated timestamp");
  const std::string ts = line.substr(i + 1, close - i - 1);
  const size_t dot = ts.find('.');
  if (dot == std::string::npos || dot == 0 || ts.size() - dot - 1 != 6)
    bad(where, "timestamp '" + ts + "' must be seconds.microseconds (6 digits)");
  for (size_t k = 0; k < ts.size(); ++k)
    if (k != dot && !std::isdigit(static_cast<unsigned char>(ts[k])))
      bad(where, "timestamp '" + ts + "' is not a number");
  // Seconds up to 10^12 (year 33658): a larger value is no candump time and would overflow the
  // replay's arithmetic in microseconds.
  const std::optional<long long> sec = parseInteger(ts.substr(0, dot), 0, 1000000000000LL);
  if (!sec) bad(where, "timestamp '" + ts + "' out of range (seconds 0..10^12)");
  e.sec = *sec;
  e.usec = *parseInteger(ts.substr(dot + 1), 0, 999999);  // six digits, checked above
  size_t p = close + 1;
  auto token = [&](std::string& out) {
    while (p < line.size() && std::isspace(static_cast<unsigned char>(line[p]))) ++p;
    const size_t b = p;
    while (p < line.size() && !std::isspace(static_cast<unsigned char>(line[p]))) ++p;
    out = line.substr(b, p - b);
  };
  std::string frame;
  token(e.iface);
  token(frame);
  if (e.iface.empty() || frame.empty()) bad(where, "expected '(ts) iface ID#DATA'");
  e.frame = parseFrame(frame, where);
  return e;
}

bool isDropCountLine(const std::string& line) { return line.rfind("DROPCOUNT:", 0) == 0; }

std::vector<LogEntry> readCanLog(const std::string& path, CanLogInfo* info) {
  std::ifstream in(path);
  if (!in) throw CanConfigError(path + ": cannot open CAN log");
  std::vector<LogEntry> out;
  if (info) *info = CanLogInfo{};
  // candump's lines are under 200 bytes (a 64-byte CAN FD frame); a line of 4 KiB is no candump line
  constexpr std::size_t kMaxLine = 4096;
  std::string line;
  int n = 0;
  while (readLine(in, line, kMaxLine, path + ":" + std::to_string(n + 1))) {
    ++n;
    size_t b = 0;
    while (b < line.size() && std::isspace(static_cast<unsigned char>(line[b]))) ++b;
    if (b == line.size()) continue;  // blank
    if (line[b] == '#') {            // a comment
      if (info) ++info->comment_lines;
      continue;
    }
    if (isDropCountLine(line.substr(b))) {  // candump: "DROPCOUNT: dropped N CAN frames on 'IF' socket (...)"
      if (info) {
        ++info->dropcount_lines;
        unsigned long long k = 0;
        if (std::sscanf(line.c_str() + b, "DROPCOUNT: dropped %llu", &k) == 1) info->dropped_frames += k;
      }
      continue;
    }
    out.push_back(parseLogLine(line, path + ":" + std::to_string(n)));
  }
  return out;
}

CanLogWriter::CanLogWriter(const std::string& path) {
  file_ = std::fopen(path.c_str(), "a");
  if (!file_) throw std::runtime_error(path + ": cannot open CAN log for writing");
}

CanLogWriter::~CanLogWriter() {
  if (file_) std::fclose(file_);
}

void CanLogWriter::write(const std::string& iface, const CanFrame& frame) {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  write(iface, frame, ts.tv_sec, ts.tv_nsec);
}

void CanLogWriter::write(const std::string& iface, const CanFrame& frame, int64_t sec, int64_t nsec) {
  LogEntry e;
  e.sec = sec;
  e.usec = nsec / 1000;  // truncated to the microsecond, as candump prints a timeval
  e.iface = iface;
  e.frame = frame;
  write(e);
}

void CanLogWriter::writeDropCount(const std::string& iface, uint64_t frames, uint64_t total) {
  if (!file_ || frames == 0) return;
  std::fprintf(file_, "DROPCOUNT: dropped %llu CAN frame%s on '%s' socket (total drops %llu)\n",
               static_cast<unsigned long long>(frames), frames > 1 ? "s" : "", iface.c_str(),
               static_cast<unsigned long long>(total));
  std::fflush(file_);
}

void CanLogWriter::write(const LogEntry& entry) {
  if (!file_) return;
  const std::string line = formatLogLine(entry) + "\n";
  std::fwrite(line.data(), 1, line.size(), file_);
  std::fflush(file_);
}

}  // namespace scv::can
