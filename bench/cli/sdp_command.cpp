// scvbench sdp solve FILE.dat-s      solve an SDPA file with the production IPM, print one JSON object
// scvbench sdp export SCENARIO.yaml --step K --out F.dat-s [--set k=v ...]
//                                     run the scenario's closed loop in-process to control step K and
//                                     write that step's online SDP (lmi-fcv / lmi-ordinary)
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "command.hpp"
#include "scv/sdp/ipm_solver.hpp"
#include "scv/sdp/sdpa_io.hpp"

#if __has_include("scv/hil/inprocess_loop.hpp") && __has_include("scv/control/lmi_controller.hpp")
#define SCV_SDP_HAVE_EXPORT 1
#include "scv/common/config.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#endif

namespace {

const char* kUsage =
    "usage: scvbench sdp solve FILE.dat-s [--tolerance T] [--max-iter N] [--time-budget-ms MS]\n"
    "                          [--max-memory-mb MB]\n"
    "         (--max-iter 1..2147483647, default 60; --time-budget-ms >= 0, 0 = none, the default)\n"
    "         Solves an SDP in SDPA sparse format (min c'x s.t. sum F_i x_i - F_0 >= 0) with the\n"
    "         production interior-point solver and prints one JSON object: status, primal_objective,\n"
    "         dual_objective, iterations, solve_time_ms (plus the residuals) and unmet_tolerances:\n"
    "         the tolerances the returned point misses ({name, value, tolerance} for gap,\n"
    "         primal_infeasibility, dual_infeasibility; empty when optimal). A problem whose solve\n"
    "         would need more than --max-memory-mb (default 4096) is refused before it is read.\n"
    "         Exit: 0 optimal/near_optimal/infeasible/unbounded, 1 no answer (max_iter, numerical_error,\n"
    "         time_budget_exceeded), 2 bad input (a malformed file names its line).\n"
    "       scvbench sdp export SCENARIO.yaml --step K --out FILE.dat-s [--set key=value ...]\n"
    "         Runs the scenario's closed loop in-process (scv_model plant + the controller, no DDS)\n"
    "         to control step K and writes that step's online SDP (mpc.controller lmi-fcv or\n"
    "         lmi-ordinary). Exit: 0 written, 1 failed, 2 bad input.\n";

std::string jsonNumber(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

int runSolve(const std::vector<std::string>& args) {
  std::optional<std::string> file;
  scv::sdp::SolverOptions o;
  scv::sdp::SdpaLimits limits;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](double& out) {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      const std::string v = args[++i];
      std::size_t used = 0;
      out = std::stod(v, &used);
      if (used != v.size() || !std::isfinite(out)) throw std::invalid_argument("bad value '" + v + "' for " + a);
    };
    double v;
    if (a == "--tolerance") {
      value(v);
      if (v <= 0.0) throw std::invalid_argument("--tolerance must be > 0");
      o.gap_tolerance = o.feasibility_tolerance = o.dual_feasibility_tolerance = v;
    } else if (a == "--max-iter") {
      value(v);
      // checked as a double before the conversion: 1e14 would wrap to a negative int
      if (v < 1 || v > std::numeric_limits<int>::max() || v != std::floor(v))
        throw std::invalid_argument("--max-iter must be an integer in 1.." +
                                    std::to_string(std::numeric_limits<int>::max()));
      o.max_iterations = static_cast<int>(v);
    } else if (a == "--time-budget-ms") {
      value(v);
      // the solver reads <= 0 as "no budget": a negative one is a typo, not a request for none
      if (v < 0) throw std::invalid_argument("--time-budget-ms must be >= 0 (0: no budget)");
      o.time_budget_ms = v;
    } else if (a == "--max-memory-mb") {
      value(v);
      if (v <= 0.0) throw std::invalid_argument("--max-memory-mb must be > 0");
      limits.max_solve_bytes = v * 1024.0 * 1024.0;
    } else if (!a.empty() && a[0] != '-' && !file) {
      file = a;
    } else {
      throw std::invalid_argument("unexpected argument '" + a + "'");
    }
  }
  if (!file) throw std::invalid_argument("no input file");
  scv::sdp::SdpProblem p;
  try {
    p = scv::sdp::readSdpaFile(*file, limits);
    p.validate();
  } catch (const std::exception& e) {
    std::cerr << "scvbench sdp solve: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  const scv::sdp::SolverResult r = scv::sdp::IpmSolver(o).solve(p);
  std::cout << "{\"status\": \"" << scv::sdp::toString(r.status)
            << "\", \"primal_objective\": " << jsonNumber(r.primal_objective)
            << ", \"dual_objective\": " << jsonNumber(r.dual_objective) << ", \"iterations\": " << r.iterations
            << ", \"solve_time_ms\": " << jsonNumber(r.solve_time_ms)
            << ", \"relative_gap\": " << jsonNumber(r.relative_gap)
            << ", \"primal_infeasibility\": " << jsonNumber(r.primal_infeasibility)
            << ", \"dual_infeasibility\": " << jsonNumber(r.dual_infeasibility) << ", \"unmet_tolerances\": [";
  const char* sep = "";
  for (const scv::sdp::UnmetTolerance& t : scv::sdp::unmetTolerances(r, o)) {
    std::cout << sep << "{\"name\": \"" << t.name << "\", \"value\": " << jsonNumber(t.value)
              << ", \"tolerance\": " << jsonNumber(t.tolerance) << "}";
    sep = ", ";
  }
  std::cout << "]}\n";
  using S = scv::sdp::SolverStatus;
  return (r.status == S::kOptimal || r.status == S::kNearOptimal || r.status == S::kInfeasible ||
          r.status == S::kUnbounded)
             ? scv::cli::kExitOk
             : scv::cli::kExitFailed;
}

int runExport(const std::vector<std::string>& args) {
#ifndef SCV_SDP_HAVE_EXPORT
  std::cerr << "scvbench sdp export: built without scv_control/scv_hil\n";
  return scv::cli::kExitFailed;
#else
  std::optional<std::string> scenario_path, out;
  std::optional<long> step;
  std::vector<std::string> sets;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--step" || a == "--out" || a == "--set") {
      if (i + 1 >= args.size()) throw std::invalid_argument("missing value after " + a);
      const std::string v = args[++i];
      if (a == "--out")
        out = v;
      else if (a == "--set")
        sets.push_back(v);
      else {
        std::size_t used = 0;
        long k = -1;
        try {
          k = std::stol(v, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != v.size() || k < 0) throw std::invalid_argument("--step must be an integer >= 0, got '" + v + "'");
        step = k;
      }
    } else if (!a.empty() && a[0] != '-' && !scenario_path) {
      scenario_path = a;
    } else {
      throw std::invalid_argument("unexpected argument '" + a + "'");
    }
  }
  if (!scenario_path || !out || !step) throw std::invalid_argument("need SCENARIO.yaml, --step K and --out FILE");
  scv::hil::Scenario s;
  std::unique_ptr<scv::hil::InProcessLoop> loop;
  try {
    s = scv::hil::loadScenario(*scenario_path, sets);
    loop = std::make_unique<scv::hil::InProcessLoop>(s);
  } catch (const std::exception& e) {
    std::cerr << "scvbench sdp export: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  const auto* lmi = dynamic_cast<const scv::control::LmiController*>(&loop->controller());
  if (!lmi || lmi->name() == "sfc") {
    std::cerr << "scvbench sdp export: " << s.file << ": mpc.controller '" << loop->controller().name()
              << "' solves no online SDP (use lmi-fcv or lmi-ordinary)\n";
    return scv::cli::kExitBadInput;
  }
  scv::hil::TickRecord rec;
  bool reached = false;
  while (loop->tick(&rec)) {
    if (rec.control_step && rec.control_index == *step) {
      reached = true;
      break;
    }
  }
  if (!reached || !lmi->lastSdp()) {
    std::cerr << "scvbench sdp export: " << s.file << ": the run has no control step " << *step << "\n";
    return scv::cli::kExitBadInput;
  }
  std::ostringstream comment;
  comment << "supercav-bench online SDP: scenario " << s.name << " (" << s.file << "), control step " << *step
          << ", t = " << rec.t << " s\n"
          << "controller " << lmi->name() << ", horizon " << lmi->problem().horizon() << ", delay "
          << lmi->problem().delay() << ", " << lmi->lastSdp()->numBlocks() << " LMIs"
          << (lmi->lastSdp()->numBlocks() > lmi->problem().numLmis()
                  ? " (the paper's " + std::to_string(lmi->problem().numLmis()) +
                        " and the min-norm tie-break block, docs/controller.md choice 16)"
                  : std::string())
          << "\n"
          << "bench solver at this step: " << scv::sdp::toString(lmi->lastResult().status) << ", objective "
          << jsonNumber(lmi->lastResult().primal_objective) << "\n"
          << "convention: min c'x s.t. sum_i F_i x_i - F_0 >= 0";
  try {
    scv::sdp::writeSdpaFile(*out, *lmi->lastSdp(), comment.str());
  } catch (const std::exception& e) {
    std::cerr << "scvbench sdp export: " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
  std::cerr << "scvbench sdp export: wrote " << *out << " (" << lmi->lastSdp()->numVariables() << " variables, "
            << lmi->lastSdp()->numBlocks() << " blocks)\n";
  return scv::cli::kExitOk;
#endif
}

int runSdp(const std::vector<std::string>& args) {
  if (args.empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return args.empty() ? scv::cli::kExitBadInput : scv::cli::kExitOk;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    if (args[0] == "solve") return runSolve(rest);
    if (args[0] == "export") return runExport(rest);
    std::cerr << "scvbench sdp: unknown subcommand '" << args[0] << "' (valid: solve, export)\n" << kUsage;
  } catch (const std::exception& e) {
    std::cerr << "scvbench sdp " << args[0] << ": " << e.what() << "\n" << kUsage;
  }
  return scv::cli::kExitBadInput;
}

}  // namespace

SCV_REGISTER_COMMAND("sdp", "SDP tools: solve an SDPA .dat-s file, export a scenario step's online SDP", &runSdp);
