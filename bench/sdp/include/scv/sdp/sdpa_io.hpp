#pragma once
// SDPA sparse format (.dat-s), the format CSDP, DSDP and SDPA read:
//   "comment lines (header lines starting with \" or *)
//   m                      number of variables
//   nblocks                number of blocks
//   s1 s2 ... snblocks     block sizes (negative = diagonal block); separators , { } ( ) allowed
//   c1 ... cm              objective
//   k b i j v              one line per nonzero upper-triangle entry of F_k (k = 0..m), 1-based
// The header's numbers may share lines; text after a complete header item on its line is a
// comment, as in SDPA's manual ("3 = mDIM", "{2, 3, -2} = bLOCKsTRUCT"), which CSDP reads too.
// with SDPA's sign convention: min c'x s.t. sum_i F_i x_i - F_0 >= 0 (see sdp_problem.hpp).
#include <cstddef>
#include <iosfwd>
#include <stdexcept>
#include <string>

#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp {

// A malformed file; what() is "<source>:<line>: <reason>".
class SdpaParseError : public std::runtime_error {
 public:
  SdpaParseError(const std::string& source, int line, const std::string& reason);
  int line() const { return line_; }

 private:
  int line_;
};

// What a read accepts before it allocates: a longer line (a stream without newlines, such as
// /dev/zero) or a problem whose solve would need more memory than max_solve_bytes
// (estimatedSolveBytes, checked once the header's block sizes are known, before any entry is
// read) is an SdpaParseError naming the line and the figure.
struct SdpaLimits {
  std::size_t max_line_bytes = std::size_t{1} << 20;  // 1 MiB
  double max_solve_bytes = 4.0 * 1024 * 1024 * 1024;  // 4 GiB
};

SdpProblem readSdpa(std::istream& in, const std::string& source_name = "<stream>", const SdpaLimits& limits = {});
// Throws SdpaParseError (line 0) if the file cannot be opened.
SdpProblem readSdpaFile(const std::string& path, const SdpaLimits& limits = {});

// Writes with 17 significant digits so that a read gives back the same doubles.
void writeSdpa(std::ostream& out, const SdpProblem& p, const std::string& comment = "");
void writeSdpaFile(const std::string& path, const SdpProblem& p, const std::string& comment = "");

}  // namespace scv::sdp
