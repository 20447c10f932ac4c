#pragma once
// CSDP 6.2 (Debian libsdp-dev) as an independent reference solver for tests and benchmarks.
// The problem is handed over through CSDP's own SDPA reader (read_prob), so CSDP sees exactly the
// file `scvbench sdp export` writes. CSDP solves max tr(C X) s.t. A_i.X = a_i with C = F_0,
// A_i = F_i, a = c: its y is our x and its primal is our dual.
#include <Eigen/Dense>
#include <string>

#include "scv/sdp/sdp_problem.hpp"

namespace scv::sdp {

struct CsdpResult {
  int return_code = -1;  // easy_sdp's: 0 success, 1 primal infeasible, 2 dual infeasible,
                         // 3 partial success (reduced accuracy), 4 max iterations, ...
  bool optimal() const { return return_code == 0; }
  double primal_objective = 0.0;  // c'x (CSDP's "dual objective")
  double dual_objective = 0.0;    // F_0 . Y (CSDP's "primal objective")
  Eigen::VectorXd x;
  double solve_time_ms = 0.0;  // initsoln + easy_sdp only (file I/O excluded)
};
const char* csdpReturnCodeName(int code);

// quiet: CSDP's iteration log (printed to stdout) is sent to /dev/null.
CsdpResult solveWithCsdp(const SdpProblem& p, bool quiet = true);

}  // namespace scv::sdp
