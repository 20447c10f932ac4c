#include "scv/sdp/csdp_reference.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

#include "scv/sdp/sdpa_io.hpp"

extern "C" {
#include <declarations.h>
}

namespace scv::sdp {

const char* csdpReturnCodeName(int code) {
  switch (code) {
    case 0:
      return "success";
    case 1:
      return "primal infeasible";
    case 2:
      return "dual infeasible";
    case 3:
      return "partial success (reduced accuracy)";
    case 4:
      return "maximum iterations";
    case 5:
      return "stuck at edge of primal feasibility";
    case 6:
      return "stuck at edge of dual infeasibility";
    case 7:
      return "lack of progress";
    case 8:
      return "X, Z or O singular";
    case 9:
      return "NaN or Inf detected";
    default:
      return "unknown";
  }
}

namespace {
// Redirects stdout to /dev/null for its lifetime (CSDP prints its log with printf).
class StdoutSilencer {
 public:
  explicit StdoutSilencer(bool on) : on_(on) {
    if (!on_) return;
    std::fflush(stdout);
    saved_ = dup(STDOUT_FILENO);
    const int devnull = open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && devnull >= 0) dup2(devnull, STDOUT_FILENO);
    if (devnull >= 0) close(devnull);
  }
  ~StdoutSilencer() {
    if (!on_ || saved_ < 0) return;
    std::fflush(stdout);
    dup2(saved_, STDOUT_FILENO);
    close(saved_);
  }

 private:
  bool on_;
  int saved_ = -1;
};
}  // namespace

CsdpResult solveWithCsdp(const SdpProblem& p, bool quiet) {
  char path[] = "/tmp/scv_csdp_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) throw std::runtime_error("solveWithCsdp: cannot create a temporary file");
  close(fd);
  writeSdpaFile(path, p);

  int n = 0, k = 0;
  struct blockmatrix C, X, Z;
  double* a = nullptr;
  double* y = nullptr;
  struct constraintmatrix* constraints = nullptr;
  CsdpResult r;
  {
    StdoutSilencer silence(quiet);
    const int rc = read_prob(path, &n, &k, &C, &a, &constraints, 0);
    std::remove(path);
    if (rc != 0)
      throw std::runtime_error("solveWithCsdp: CSDP could not read the problem (code " + std::to_string(rc) + ")");
    const auto t0 = std::chrono::steady_clock::now();
    initsoln(n, k, C, a, constraints, &X, &y, &Z);
    double pobj = 0.0, dobj = 0.0;
    r.return_code = easy_sdp(n, k, C, a, constraints, 0.0, &X, &y, &Z, &pobj, &dobj);
    r.solve_time_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    r.primal_objective = dobj;
    r.dual_objective = pobj;
  }
  r.x.resize(k);
  for (int i = 0; i < k; ++i) r.x[i] = y[i + 1];
  free_prob(n, k, C, a, constraints, X, y, Z);
  return r;
}

}  // namespace scv::sdp
