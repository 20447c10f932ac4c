// Per-step solve time of the constrained lmi-fcv (docs/constrained.md) over hil-step.yaml in the
// in-process loop (nonlinear plant, the bench's actuator model with its limits and lag), and CSDP
// on the same SDPs in the same run (every K-th step's problem, the controller's history and
// previous command, unnormalised): time ratio and objective agreement. Prints one table
// (figures for docs/performance.md, "Constrained LMI").
// Both terminal sets (mpc.lmi.terminal: online, scaled) in one run, with the ratio scaled / online.
//   build/bin/bench_lmi_constrained [--scenario FILE] [--csdp-every K] [--set key=value ...]
//                                   [--per-step] [--terminal online|scaled]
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
struct Figures {
  double p50 = 0, p99 = 0, max = 0, it50 = 0, it99 = 0;
};

// One variant's closed loop and its twin's timing; false when the scenario has no rate form.
bool runVariant(const std::string& scenario, const std::vector<std::string>& sets, int csdp_every, bool per_step,
                Figures& fig) {
  const scv::hil::Scenario s = scv::hil::loadScenario(scenario, sets);
  const scv::control::ControllerContext ctx = scv::hil::controllerContext(s);
  scv::control::LmiControllerConfig cfg = scv::control::parseLmiControllerConfig(s.mpc, s.file);
  cfg.time_budget_ms = 0.0;  // every solve to its tolerance
  // The controller the loop runs is the factory's; a twin fed the same inputs is timed here.
  scv::control::LmiController c(scv::control::LmiController::Kind::kFcv, ctx, cfg);
  if (!c.rateProblem()) {
    std::fprintf(stderr, "%s: no rate limit on: the rate form is not used\n", scenario.c_str());
    return false;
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
  std::vector<double> ours_ms, csdp_ms, ratio, rel_err, rel_err_dual;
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
        // CSDP's dual objective F_0 . Y: its x violates the LMIs by ~1e-10, which the slack weights
        // (|c| ~ 1e6) turn into up to 2 % of c'x on the scaled problem (tests/control/lmi_scaled_terminal_test.cpp)
        if (ref.dual_objective > 1e-2)
          rel_err_dual.push_back(std::fabs(c.lastResult().primal_objective - ref.dual_objective) /
                                 std::fabs(ref.dual_objective));
      }
    }
    prev = o.u;
  }
  const auto summary = loop.summary();
  const double settling = summary.settling_time_s.value_or(-1.0);
  std::printf("constrained lmi-fcv (rate form, terminal %s), %s, %zu steps, settling %.3f s\n", cfg.terminal.c_str(),
              s.name.c_str(), inputs.size(), settling);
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
  std::printf("  objective |ours - CSDP's F0.Y| / |F0.Y| (%zu instances with F0.Y > 1e-2)  p50 %.1e  max %.1e\n",
              rel_err_dual.size(), pct(rel_err_dual, 50), pct(rel_err_dual, 100));
  fig = {pct(ours_ms, 50), pct(ours_ms, 99), pct(ours_ms, 100), pct(iters, 50), pct(iters, 99)};
  return true;
}
}  // namespace

int main(int argc, char** argv) {
  std::string scenario = std::string(SCV_CONFIG_DIR) + "/scenarios/hil-step.yaml";
  int csdp_every = 5;
  bool per_step = false;  // one line per step: iterations, time, status, objective, command
  std::string terminal;   // empty: both
  std::vector<std::string> sets = {"mpc.controller=lmi-fcv"};
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--scenario" && i + 1 < argc)
      scenario = argv[++i];
    else if (a == "--csdp-every" && i + 1 < argc)
      csdp_every = std::max(1, std::atoi(argv[++i]));
    else if (a == "--set" && i + 1 < argc)
      sets.push_back(argv[++i]);
    else if (a == "--terminal" && i + 1 < argc)
      terminal = argv[++i];
    else if (a == "--per-step")
      per_step = true;
    else {
      std::fprintf(stderr,
                   "usage: %s [--scenario FILE] [--csdp-every K] [--set key=value ...] [--per-step] [--terminal "
                   "online|scaled]\n",
                   argv[0]);
      return 2;
    }
  }
  std::vector<std::string> terminals = {"online", "scaled"};
  if (!terminal.empty()) terminals = {terminal};
  // Both terminal sets (mpc.lmi.terminal, docs/constrained.md) in the same run, each on its own
  // closed loop, unless --terminal names one.
  std::vector<Figures> figs;
  for (const std::string& t : terminals) {
    std::vector<std::string> v = sets;
    v.push_back("mpc.lmi.terminal=" + t);
    Figures f;
    if (!runVariant(scenario, v, csdp_every, per_step, f)) return 2;
    figs.push_back(f);
  }
  if (figs.size() == 2)
    std::printf("scaled / online: step ms p50 %.2f  p99 %.2f  max %.2f   iterations p50 %.2f  p99 %.2f\n",
                figs[1].p50 / figs[0].p50, figs[1].p99 / figs[0].p99, figs[1].max / figs[0].max,
                figs[1].it50 / figs[0].it50, figs[1].it99 / figs[0].it99);
  return 0;
}
