// SDPA .dat-s files as `scvbench sdp solve FILE` reads them (readSdpaFile). Documented error:
// scv::sdp::SdpaParseError. What is accepted must be a valid problem whose estimated solve memory is
// within the limit, and must read back the same after writeSdpa (the tests' and export's format).
// The line limit is 4 KiB here instead of 1 MiB, so that inputs of fuzzing size reach it.
#include <cstdint>
#include <sstream>
#include <stdexcept>
#include <string>

#include "fuzz_support.hpp"
#include "scv/sdp/sdpa_io.hpp"

namespace {
bool sameProblem(const scv::sdp::SdpProblem& a, const scv::sdp::SdpProblem& b) {
  if (a.block_sizes != b.block_sizes || a.c.size() != b.c.size() || a.F.size() != b.F.size()) return false;
  for (Eigen::Index i = 0; i < a.c.size(); ++i)
    if (a.c[i] != b.c[i]) return false;
  for (std::size_t k = 0; k < a.F.size(); ++k) {
    if (a.F[k].size() != b.F[k].size()) return false;
    for (std::size_t e = 0; e < a.F[k].size(); ++e) {
      const auto &x = a.F[k][e], &y = b.F[k][e];
      if (x.block != y.block || x.row != y.row || x.col != y.col || x.value != y.value) return false;
    }
  }
  return true;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  const scv::fuzz::Input raw = scv::fuzz::input(data, size);
  static scv::fuzz::ScratchFile file(".dat-s");
  const std::string& path = file.write(raw.bytes);
  scv::sdp::SdpaLimits limits;
  limits.max_line_bytes = 4096;
  scv::sdp::SdpProblem p;
  try {
    p = scv::sdp::readSdpaFile(path, limits);
  } catch (const scv::sdp::SdpaParseError&) {
    return 0;
  }
  scv::fuzz::accepted(raw);
  if (!(scv::sdp::estimatedSolveBytes(p.block_sizes, p.numVariables()) <= limits.max_solve_bytes))
    scv::fuzz::broken("accepted a problem beyond max_solve_bytes");
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    scv::fuzz::broken(std::string("accepted an invalid problem: ") + e.what());
  }
  std::ostringstream out;
  scv::sdp::writeSdpa(out, p);
  std::istringstream back(out.str());
  try {
    if (!sameProblem(p, scv::sdp::readSdpa(back, "<written>")))
      scv::fuzz::broken("writeSdpa then readSdpa gives another problem");
  } catch (const scv::sdp::SdpaParseError& e) {
    scv::fuzz::broken(std::string("readSdpa refuses what writeSdpa wrote: ") + e.what());
  }
  return 0;
}
