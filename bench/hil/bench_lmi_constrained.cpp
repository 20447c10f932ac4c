// Per-step solve time of the constrained lmi-fcv (docs/constrained.md) over hil-step.yaml in the
// in-process loop (nonlinear plant, the bench's actuator model with its limits and lag), and CSDP
// on the same SDPs in the same run (every K-th step's problem, the controller's history and
// previous command, unnormalised): time ratio and objective agreement. Prints one table
// (figures for docs/performance.md, "Constrained LMI").
//   build/bin/bench_lmi_constrained [--scenario FILE] [--csdp-every K] [--set key=value ...]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "scv/control/lmi_controller.hpp"
#include "scv/control/lmi_rate_problem.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/sdp/csdp_reference.hpp"

namespace {
double pct(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double rank = std::ceil(p / 100.0 * static_cast<double>(v.size()));
  return v[static_cast<std::size_t>(std::clamp(rank, 1.0, static_cast<double>(v.size()))) - 1];
}
}  // namespace

int main(int argc, char** argv) {
  std::string scenario = std::string(SCV_CONFIG_DIR) + "/scenarios/hil-step.yaml";
  int csdp_every = 5;
  bool per_step = false;  // one line per step: iterations, time, status, objective, command
  std::vector<std::string> sets = {"mpc.controller=lmi-fcv"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenario" && i + 1 < argc)
      scenario = argv[++i];
    else if (a == "--csdp-every" && i + 1 < argc)
      csdp_every = std::max(1, std::atoi(argv[++i]));
    else if (a == "--set" && i + 1 < argc)
      sets.push_back(argv[++i]);
    else if (a == "--per-step")
      per_step = true;
    else {
      std::fprintf(stderr, "usage: %s [--scenario FILE] [--csdp-every K] [--set key=value ...] [--per-step]\n",
                   argv[0]);
      return 2;
    }
  }
  const scv::hil::Scenario s = scv::hil::loadScenario(scenario, sets);
  const scv::control::ControllerContext ctx = scv::hil::controllerContext(s);
  scv::control::LmiControllerConfig cfg = scv::control::parseLmiControllerConfig(s.mpc, s.file);
  cfg.time_budget_ms = 0.0;  // every solve to its tolerance
  // The controller the loop runs is the factory's; a twin fed the same inputs is timed here.
  scv::control::LmiController c(scv::control::LmiController::Kind::kFcv, ctx, cfg);
  if (!c.rateProblem()) {
    std::fprintf(stderr, "%s: no rate limit on: the rate form is not used\n", scenario.c_str());
    return 2;
  }
  std::vector<scv::control::ControlInput> inputs;
  scv::hil::InProcessLoop loop(s);
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step) return;
    scv::control::ControlInput in;
    in.step = static_cast<long>(inputs.size());
    in.x = r.truth;
    in.x_ref = r.reference;
    inputs.push_back(in);
  });
  std::vector<double> ours_ms, csdp_ms, ratio, rel_err;
  std::vector<double> iters;
  scv::sdp::PhaseTimings phases;  // the solver's, summed over the steps (docs/solver.md)
  Eigen::Vector2d prev = ctx.model.u_trim;
  for (const auto& in : inputs) {
    const Eigen::Vector2d du_prev = prev - ctx.model.u_trim;
    const auto t0 = std::chrono::steady_clock::now();
    const scv::control::ControlOutput o = c.step(in);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    ours_ms.push_back(ms);
    iters.push_back(o.iterations);
    phases += c.lastResult().timings;
    if (per_step)
      std::printf("step %3ld  iterations %2d  ms %.3f  status %d  objective %.4g  du %.3f %.3f\n", in.step,
                  o.iterations, ms, static_cast<int>(o.status), c.lastResult().primal_objective,
                  o.u(0) - ctx.model.u_trim(0), o.u(1) - ctx.model.u_trim(1));
    if (in.step % csdp_every == 0 && in.step >= 3) {
      const auto hist = c.lastHistory();
      const std::vector<Eigen::Vector4d> past(hist.begin() + 1, hist.end());
      const scv::sdp::SdpProblem sdp = c.rateProblem()->build(hist.front(), past, du_prev);
      const auto t1 = std::chrono::steady_clock::now();
      const scv::sdp::CsdpResult ref = scv::sdp::solveWithCsdp(sdp);
      const double cms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
      if (ref.return_code == 0) {
        csdp_ms.push_back(cms);
        ratio.push_back(cms / ms);
        // CSDP's accuracy is absolute near 1e-4 on these data: below an objective of 1e-2 (the
        // step's tail, errors of millimetres) its objective is not a reference (it goes negative).
        if (ref.primal_objective > 1e-2)
          rel_err.push_back(std::fabs(c.lastResult().primal_objective - ref.primal_objective) /
                            std::fabs(ref.primal_objective));
      }
    }
    prev = o.u;
  }
  std::printf("constrained lmi-fcv (rate form), %s, %zu steps\n", s.name.c_str(), inputs.size());
  std::printf("  ours  step ms  p50 %.3f  p99 %.3f  max %.3f   IPM iterations p50 %.0f  p99 %.0f  max %.0f\n",
              pct(ours_ms, 50), pct(ours_ms, 99), pct(ours_ms, 100), pct(iters, 50), pct(iters, 99), pct(iters, 100));
  const double per = 1e3 / std::max(phases.solves, 1);
  std::printf(
      "  ours  solver phases, ms per solve (%d solves, %d iterations): schur %.3f  step lengths %.3f  "
      "corrector %.3f  predictor %.3f  factorize %.3f  residuals %.3f  prepare %.3f  total %.3f\n",
      phases.solves, phases.iterations, per * phases.schur, per * phases.step_lengths, per * phases.corrector,
      per * phases.predictor, per * phases.factorize, per * phases.residuals, per * phases.prepare,
      per * phases.total());
  std::printf("  CSDP solve ms  p50 %.3f  p99 %.3f  (%zu instances, every %d-th step, CSDP success only)\n",
              pct(csdp_ms, 50), pct(csdp_ms, 99), csdp_ms.size(), csdp_every);
  std::printf("  CSDP / ours time ratio  p50 %.1f  min %.1f\n", pct(ratio, 50), pct(ratio, 0.0001));
  std::printf("  objective |ours - CSDP| / |CSDP| (%zu instances with objective > 1e-2)  p50 %.1e  max %.1e\n",
              rel_err.size(), pct(rel_err, 50), pct(rel_err, 100));
  return 0;
}
