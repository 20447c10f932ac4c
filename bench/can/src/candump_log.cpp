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
  std::string s;
  const int digits = f.extended ? 8 : 3;
  for (int i = digits - 1; i >= 0; --i) s += kHex[(f.id >> (4 * i)) & 0xF];
  s += '#';
  if (f.rtr) {
    s += 'R';
    if (f.dlc > 0) s += static_cast<char>('0' + f.dlc);  // candump writes R<dlc> for dlc > 0
    return s;
  }
  for (int i = 0; i < f.dlc && i < 8; ++i) {
    s += kHex[f.data[i] >> 4];
    s += kHex[f.data[i] & 0xF];
  }
  return s;
}

std::string formatLogLine(const LogEntry& e) {
  char ts[48];
  std::snprintf(ts, sizeof ts, "(%lld.%06lld) ", static_cast<long long>(e.sec), static_cast<long long>(e.usec));
  return ts + e.iface + " " + formatFrame(e.frame);
}

CanFrame parseFrame(const std::string& text, const std::string& where) {
  const size_t hash = text.find('#');
  if (hash == std::string::npos) bad(where, "frame '" + text + "' has no '#'");
  const std::string id = text.substr(0, hash);
  const std::string data = text.substr(hash + 1);
  CanFrame f;
  if (id.size() != 3 && id.size() != 8)
    bad(where, "frame id '" + id + "' must have 3 (standard) or 8 (extended) hex digits");
  uint32_t v = 0;
  for (char c : id) {
    const int h = hexValue(c);
    if (h < 0) bad(where, "frame id '" + id + "' is not hex");
    v = (v << 4) | static_cast<uint32_t>(h);
  }
  f.extended = id.size() == 8;
  if (f.extended) {
    if (v > 0x1FFFFFFF) bad(where, "extended id '" + id + "' exceeds 29 bits");
  } else if (v > 0x7FF) {
    bad(where, "standard id '" + id + "' exceeds 11 bits");
  }
  f.id = v;
  if (!data.empty() && data[0] == '#') bad(where, "CAN FD frame ('##') is not supported (classic CAN only)");
  if (!data.empty() && (data[0] == 'R' || data[0] == 'r')) {
    f.rtr = true;
    if (data.size() == 2 && data[1] >= '0' && data[1] <= '8')
      f.dlc = static_cast<uint8_t>(data[1] - '0');
    else if (data.size() != 1)
      bad(where, "bad RTR frame '" + text + "'");
    return f;
  }
  std::string hex;
  for (char c : data)
    if (c != '.') hex += c;  // cansend accepts '.' separators between bytes
  if (hex.size() % 2 != 0) bad(where, "frame data '" + data + "' has an odd number of hex digits");
  if (hex.size() > 16) bad(where, "frame data '" + data + "' longer than 8 bytes");
  f.dlc = static_cast<uint8_t>(hex.size() / 2);
  for (size_t i = 0; i < f.dlc; ++i) {
    const int hi = hexValue(hex[2 * i]), lo = hexValue(hex[2 * i + 1]);
    if (hi < 0 || lo < 0) bad(where, "frame data '" + data + "' is not hex");
    f.data[i] = static_cast<uint8_t>(hi << 4 | lo);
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

std::vector<LogEntry> readCanLog(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw CanConfigError(path + ": cannot open CAN log");
  std::vector<LogEntry> out;
  // candump's lines are under 100 bytes; a line of 4 KiB is no candump line
  constexpr std::size_t kMaxLine = 4096;
  std::string line;
  int n = 0;
  while (readLine(in, line, kMaxLine, path + ":" + std::to_string(n + 1))) {
    ++n;
    bool blank = true;
    for (char c : line)
      if (!std::isspace(static_cast<unsigned char>(c))) blank = false;
    if (blank) continue;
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
  LogEntry e;
  e.sec = ts.tv_sec;
  e.usec = ts.tv_nsec / 1000;
  e.iface = iface;
  e.frame = frame;
  write(e);
}

void CanLogWriter::write(const LogEntry& entry) {
  if (!file_) return;
  const std::string line = formatLogLine(entry) + "\n";
  std::fwrite(line.data(), 1, line.size(), file_);
  std::fflush(file_);
}

}  // namespace scv::can
