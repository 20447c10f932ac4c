#include "scv/sdp/sdpa_io.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <istream>
#include <map>
#include <ostream>
#include <sstream>
#include <tuple>
#include <vector>

namespace scv::sdp {

SdpaParseError::SdpaParseError(const std::string& source, int line, const std::string& reason)
    : std::runtime_error(source + ":" + std::to_string(line) + ": " + reason), line_(line) {}

namespace {

struct Token {
  std::string text;
  int line;
};

// SDPA allows , { } ( ) as separators in the header; we accept them everywhere. header: '=' too
// (SDPA's manual annotates the header as "3 = mDIM", sometimes written without spaces).
std::vector<std::string> splitLine(const std::string& line, bool header) {
  std::string s = line;
  for (char& ch : s)
    if (ch == ',' || ch == '{' || ch == '}' || ch == '(' || ch == ')' || ch == '\t' || ch == '\r' ||
        (header && ch == '='))
      ch = ' ';
  std::istringstream is(s);
  std::vector<std::string> out;
  std::string t;
  while (is >> t) out.push_back(t);
  return out;
}

bool parseDouble(const std::string& t, double& v) {
  // Fortran-style exponents (1.0D+00) appear in some generated files.
  std::string s = t;
  for (char& ch : s)
    if (ch == 'd' || ch == 'D') ch = 'e';
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return end != s.c_str() && *end == '\0' && errno != ERANGE && std::isfinite(v);
}

bool parseInt(const std::string& t, long& v) {
  char* end = nullptr;
  errno = 0;
  v = std::strtol(t.c_str(), &end, 10);
  if (end != t.c_str() && *end == '\0' && errno != ERANGE) return true;
  // Some writers print integers as 3.0 in the header.
  double d;
  if (parseDouble(t, d) && d == std::floor(d) && std::fabs(d) < 1e9) {
    v = static_cast<long>(d);
    return true;
  }
  return false;
}

}  // namespace

namespace {
// std::getline with a cap: false at the end of the stream; throws past max_bytes (a stream with no
// newline would otherwise be read into memory whole).
bool readLine(std::istream& in, std::string& line, std::size_t max_bytes, const std::string& src, int lineno) {
  line.clear();
  std::istream::sentry ok(in, true);
  if (!ok) return false;
  std::streambuf* sb = in.rdbuf();
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return !line.empty();
    }
    if (c == '\n') return true;
    if (line.size() >= max_bytes)
      throw SdpaParseError(src, lineno,
                           "line is longer than " + std::to_string(max_bytes) + " bytes (not an SDPA file?)");
    line.push_back(static_cast<char>(c));
  }
}

std::string mebibytes(double bytes) {
  std::ostringstream os;
  os << std::fixed << std::setprecision(0) << bytes / (1024.0 * 1024.0) << " MiB";
  return os.str();
}
}  // namespace

SdpProblem readSdpa(std::istream& in, const std::string& src, const SdpaLimits& limits) {
  std::string line;
  int lineno = 0;
  // Header tokens (m, nblocks, block sizes, c) may be spread over lines; entries are one per line.
  std::vector<Token> header;
  long m = -1, nblocks = -1;
  SdpProblem p;
  size_t needed_header = 2;  // grows once m and nblocks are known
  bool header_done = false;
  std::map<std::tuple<long, long, long, long>, int> seen;  // (k, b, i, j) -> line

  auto finishHeader = [&]() {
    // header = [m, nblocks, sizes..., c...]
    p.block_sizes.clear();
    for (long b = 0; b < nblocks; ++b) {
      long s;
      const Token& t = header[2 + b];
      if (!parseInt(t.text, s)) throw SdpaParseError(src, t.line, "block size '" + t.text + "' is not an integer");
      if (s == 0) throw SdpaParseError(src, t.line, "block " + std::to_string(b + 1) + " has size 0");
      if (std::labs(s) > 100000) throw SdpaParseError(src, t.line, "block size " + t.text + " is too large");
      p.block_sizes.push_back(static_cast<int>(s));
    }
    const double need = estimatedSolveBytes(p.block_sizes, m);
    if (need > limits.max_solve_bytes)
      throw SdpaParseError(src, header[2 + nblocks - 1].line,
                           "solving this problem needs about " + mebibytes(need) +
                               " (blocks and Schur complement), more " + "than the limit of " +
                               mebibytes(limits.max_solve_bytes) + " (--max-memory-mb raises it)");
    p.c.resize(m);
    for (long i = 0; i < m; ++i) {
      const Token& t = header[2 + nblocks + i];
      if (!parseDouble(t.text, p.c[i]))
        throw SdpaParseError(src, t.line,
                             "objective entry c" + std::to_string(i + 1) + " '" + t.text + "' is not a finite number");
    }
    p.F.assign(m + 1, {});
    header_done = true;
  };

  // Whether the header tokens so far end one of its items (m, nblocks, the block sizes, c): where
  // SDPA's manual ends a header line, and text after it on that line is a comment ("2 = nBLOCK",
  // "{2, 3, -2} = bLOCKsTRUCT"), as CSDP reads it. Text inside an item stays an error.
  auto itemComplete = [&]() {
    const size_t h = header.size();
    return h == 1 || h == 2 || (h > 2 && (h == static_cast<size_t>(2 + nblocks) || h == needed_header));
  };
  while (readLine(in, line, limits.max_line_bytes, src, lineno + 1)) {
    ++lineno;
    if (!header_done) {
      const size_t k = line.find_first_not_of(" \t");
      if (k != std::string::npos && (line[k] == '"' || line[k] == '*')) continue;
    }
    std::vector<std::string> toks = splitLine(line, !header_done);
    if (toks.empty()) continue;
    if (!header_done) {
      bool took_token = false;  // a header token was taken from this line
      for (const std::string& t : toks) {
        double ignored;
        if (took_token && itemComplete() && !parseDouble(t, ignored)) break;  // a trailing comment
        if (header.size() >= needed_header) {
          finishHeader();  // a malformed header token before this one is the error to report
          throw SdpaParseError(src, lineno, "unexpected token '" + t + "' after the objective vector");
        }
        took_token = true;
        header.push_back({t, lineno});
        if (header.size() == 1) {
          if (!parseInt(t, m) || m < 1 || m > 10000000)
            throw SdpaParseError(src, lineno, "number of variables '" + t + "' is not a positive integer");
          needed_header = 2;
        } else if (header.size() == 2) {
          if (!parseInt(t, nblocks) || nblocks < 1 || nblocks > 1000000)
            throw SdpaParseError(src, lineno, "number of blocks '" + t + "' is not a positive integer");
          needed_header = 2 + nblocks + m;
        }
      }
      if (header.size() == needed_header && needed_header > 2) finishHeader();
      continue;
    }
    if (toks.size() != 5)
      throw SdpaParseError(src, lineno,
                           "expected 5 fields 'matrix block row col value', found " + std::to_string(toks.size()));
    long k, b, i, j;
    double v;
    if (!parseInt(toks[0], k) || k < 0 || k > m)
      throw SdpaParseError(src, lineno, "matrix number '" + toks[0] + "' is not in 0.." + std::to_string(m));
    if (!parseInt(toks[1], b) || b < 1 || b > nblocks)
      throw SdpaParseError(src, lineno, "block number '" + toks[1] + "' is not in 1.." + std::to_string(nblocks));
    const long n = std::labs(p.block_sizes[b - 1]);
    if (!parseInt(toks[2], i) || i < 1 || i > n)
      throw SdpaParseError(src, lineno, "row '" + toks[2] + "' is not in 1.." + std::to_string(n));
    if (!parseInt(toks[3], j) || j < 1 || j > n)
      throw SdpaParseError(src, lineno, "column '" + toks[3] + "' is not in 1.." + std::to_string(n));
    if (!parseDouble(toks[4], v)) throw SdpaParseError(src, lineno, "value '" + toks[4] + "' is not a finite number");
    if (i > j) std::swap(i, j);  // the matrix is symmetric; either triangle names the same entry
    if (p.block_sizes[b - 1] < 0 && i != j)
      throw SdpaParseError(src, lineno, "off-diagonal entry in diagonal block " + std::to_string(b));
    auto [it, fresh] = seen.emplace(std::make_tuple(k, b, i, j), lineno);
    if (!fresh)
      throw SdpaParseError(src, lineno,
                           "entry (" + std::to_string(i) + "," + std::to_string(j) + ") of F" + std::to_string(k) +
                               " block " + std::to_string(b) + " already given on line " + std::to_string(it->second));
    if (v != 0.0) p.F[k].push_back({static_cast<int>(b - 1), static_cast<int>(i - 1), static_cast<int>(j - 1), v});
  }
  if (!header_done) {
    const char* what = m < 0                                              ? "the number of variables"
                       : nblocks < 0                                      ? "the number of blocks"
                       : header.size() < static_cast<size_t>(2 + nblocks) ? "block sizes"
                                                                          : "objective entries";
    throw SdpaParseError(src, lineno, std::string("file ends before ") + what + " (header incomplete)");
  }
  return p;
}

SdpProblem readSdpaFile(const std::string& path, const SdpaLimits& limits) {
  std::ifstream f(path);
  if (!f) throw SdpaParseError(path, 0, "cannot open file");
  return readSdpa(f, path, limits);
}

void writeSdpa(std::ostream& out, const SdpProblem& p, const std::string& comment) {
  p.validate();
  std::ostringstream os;
  os << std::setprecision(17);
  if (!comment.empty()) {
    std::istringstream cs(comment);
    std::string l;
    while (std::getline(cs, l)) os << "\"" << l << "\n";
  }
  os << p.numVariables() << "\n" << p.numBlocks() << "\n";
  for (int b = 0; b < p.numBlocks(); ++b) os << (b ? " " : "") << p.block_sizes[b];
  os << "\n";
  for (int i = 0; i < p.numVariables(); ++i) os << (i ? " " : "") << p.c[i];
  os << "\n";
  for (size_t k = 0; k < p.F.size(); ++k)
    for (const SdpEntry& e : p.F[k])
      os << k << " " << e.block + 1 << " " << e.row + 1 << " " << e.col + 1 << " " << e.value << "\n";
  out << os.str();
}

void writeSdpaFile(const std::string& path, const SdpProblem& p, const std::string& comment) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error(path + ": cannot open for writing");
  writeSdpa(f, p, comment);
  if (!f) throw std::runtime_error(path + ": write failed");
}

}  // namespace scv::sdp
