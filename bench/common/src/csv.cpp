#include "scv/common/csv.hpp"

#include <charconv>
#include <cmath>
#include <set>
#include <sstream>
#include <system_error>

namespace scv::common {

namespace {
std::string formatWhat(const std::string& file, int line, const std::string& reason) {
  std::ostringstream os;
  os << file << ":" << line << ": " << reason;
  return os.str();
}

std::string trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return std::string(s.substr(b, e - b));
}

std::vector<std::string> splitCells(const std::string& line) {
  std::vector<std::string> cells;
  std::size_t start = 0;
  while (true) {
    const auto comma = line.find(',', start);
    cells.push_back(
        trim(std::string_view(line).substr(start, comma == std::string::npos ? std::string::npos : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return cells;
}
}  // namespace

CsvError::CsvError(std::string file_, int line_, std::string reason_)
    : std::runtime_error(formatWhat(file_, line_, reason_)),
      file(std::move(file_)),
      line(line_),
      reason(std::move(reason_)) {}

std::string formatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  // Shortest representation that round-trips: deterministic and lossless.
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

CsvWriter::CsvWriter(const std::string& path, std::vector<std::string> header)
    : path_(path), header_(std::move(header)), out_(path, std::ios::out | std::ios::trunc | std::ios::binary) {
  if (!out_) throw std::runtime_error(path + ": cannot open for writing");
  if (header_.empty()) throw std::invalid_argument(path + ": CSV header must not be empty");
  for (const auto& h : header_)
    if (h.empty() || h.find_first_of(",\r\n") != std::string::npos)
      throw std::invalid_argument(path + ": CSV column name '" + h + "' is empty or contains a separator");
  std::string h;
  for (std::size_t i = 0; i < header_.size(); ++i) h += (i ? "," : "") + header_[i];
  h += "\n";
  out_ << h;
}

void CsvWriter::writeRow(const std::vector<double>& row) {
  if (row.size() != header_.size())
    throw std::invalid_argument(path_ + ": row has " + std::to_string(row.size()) + " cells, header has " +
                                std::to_string(header_.size()));
  buf_.clear();
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (i) buf_ += ',';
    buf_ += formatNumber(row[i]);
  }
  buf_ += '\n';
  out_ << buf_;
  if (!out_) throw std::runtime_error(path_ + ": write failed");
  ++rows_;
}

void CsvWriter::flush() {
  out_.flush();
  if (!out_) throw std::runtime_error(path_ + ": write failed");
}

std::size_t CsvTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  throw std::out_of_range(file + ": no column '" + name + "'");
}

bool CsvTable::hasColumn(const std::string& name) const {
  for (const auto& h : header)
    if (h == name) return true;
  return false;
}

std::vector<double> CsvTable::columnValues(const std::string& name) const {
  const std::size_t c = column(name);
  std::vector<double> v;
  v.reserve(rows.size());
  for (const auto& r : rows) v.push_back(r[c]);
  return v;
}

namespace {
// std::getline with a cap: false at the end of the stream, throws past max_bytes (a stream without
// newlines, /dev/zero or a binary file, would otherwise be read into memory whole).
bool readLine(std::istream& in, std::string& line, std::size_t max_bytes, const std::string& path, int line_no) {
  line.clear();
  std::streambuf* sb = in.rdbuf();
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) return !line.empty();
    if (c == '\n') return true;
    if (line.size() >= max_bytes)
      throw CsvError(path, line_no, "line longer than " + std::to_string(max_bytes) + " bytes (not a CSV file?)");
    line.push_back(static_cast<char>(c));
  }
}
}  // namespace

CsvTable readCsv(const std::string& path, const std::vector<std::string>& required_columns) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw CsvError(path, 0, "cannot open file");
  CsvTable t;
  t.file = path;
  std::string line;
  int lineNo = 0;
  bool haveHeader = false;
  while (readLine(in, line, kMaxLineBytes, path, lineNo + 1)) {
    ++lineNo;
    if (trim(line).empty()) {
      if (!haveHeader) throw CsvError(path, lineNo, "expected a header line, got an empty line");
      continue;
    }
    auto cells = splitCells(line);
    if (!haveHeader) {
      std::set<std::string> seen;
      for (const auto& c : cells) {
        if (c.empty()) throw CsvError(path, lineNo, "empty column name in header");
        if (!seen.insert(c).second) throw CsvError(path, lineNo, "duplicate column '" + c + "'");
      }
      t.header = cells;
      for (const auto& r : required_columns)
        if (!seen.count(r)) throw CsvError(path, lineNo, "missing column '" + r + "'");
      haveHeader = true;
      continue;
    }
    if (cells.size() != t.header.size())
      throw CsvError(path, lineNo,
                     "expected " + std::to_string(t.header.size()) + " cells, got " + std::to_string(cells.size()));
    std::vector<double> row(cells.size());
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const std::string& c = cells[i];
      const char* b = c.data();
      const char* e = c.data() + c.size();
      if (!c.empty() && *b == '+') ++b;  // from_chars does not take a leading '+'
      double v = 0;
      const auto r = std::from_chars(b, e, v);
      if (c.empty() || r.ptr != e || (r.ec != std::errc() && r.ec != std::errc::result_out_of_range))
        throw CsvError(path, lineNo, "column '" + t.header[i] + "': '" + c + "' is not a number");
      if (r.ec == std::errc::result_out_of_range || !std::isfinite(v))
        throw CsvError(path, lineNo, "column '" + t.header[i] + "': non-finite value '" + c + "'");
      row[i] = v;
    }
    t.rows.push_back(std::move(row));
    t.lines.push_back(lineNo);
  }
  if (!haveHeader) throw CsvError(path, 1, "empty file, expected a header line");
  return t;
}

}  // namespace scv::common
