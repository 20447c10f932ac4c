// Per-step time of the lmpc controller over the 1 m depth step (scv_model's nonlinear VehiclePlant,
// in process, actuator limits +-0.5 rad and 10 rad/s on both channels, which lmpc's commands meet,
// so the plant gets the commands as they are), and Ipopt on the same QPs in the same run.
//   build/bin/bench_lmpc_step [--cpu K] [--repeat R] [--horizon N] [--steps S] [--cold] [--no-ipopt]
// --cpu K pins the process to CPU K. --repeat R runs the loop R times, alternating ours and Ipopt
// (each loop's QPs go to Ipopt right after it), the figures pooled over all. "step" is
// LmpcController::step (history, linear term, bounds, QP, command); "qp" the solver's own total
// (Result::timings); Ipopt's is OptimizeTNLP on the same problem (application reused).
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_stats.hpp"
#include "scv/control/lmpc.hpp"
#include "scv/control/qp_ipopt.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"
#include "scv/model/plant.hpp"

namespace {

using scv::bench::percentile;

void row(const char* name, const std::vector<double>& v) {
  std::printf("%-22s p50 %8.1f us  p99 %8.1f us  max %8.1f us  (n = %zu)\n", name, percentile(v, 50), percentile(v, 99),
              v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()), v.size());
}

}  // namespace

int main(int argc, char** argv) {
  int cpu = -1, repeat = 3, horizon = 25, steps = 125;
  bool cold = false, ipopt = true;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::atoi(argv[++i]) : 0; };
    if (a == "--cpu")
      cpu = next();
    else if (a == "--repeat")
      repeat = std::max(1, next());
    else if (a == "--horizon")
      horizon = std::max(1, next());
    else if (a == "--steps")
      steps = std::max(1, next());
    else if (a == "--cold")
      cold = true;
    else if (a == "--no-ipopt")
      ipopt = false;
    else {
      std::fprintf(stderr, "usage: %s [--cpu K] [--repeat R] [--horizon N] [--steps S] [--cold] [--no-ipopt]\n",
                   argv[0]);
      return 2;
    }
  }
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof(set), &set) != 0) std::perror("sched_setaffinity");
  }
  const auto params = scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml");
  scv::control::ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(params), 0.008);
  ctx.V = params.V;
  for (auto& c : ctx.limits.channel) c.travel_limit = c.rate_limit = true;
  scv::control::LmpcConfig cfg;
  cfg.horizon = horizon;
  cfg.time_budget_ms = 0.0;  // measure the whole solve
  cfg.warm_start = !cold;

  std::vector<double> step_us, step_cpu_us, qp_us, ipopt_us, ratio;
  std::vector<double> iters, ipopt_iters;
  double worst_obj_rel = 0.0, worst_z = 0.0;
  double setup_sum = 0.0, factor_sum = 0.0, dir_sum = 0.0, total_sum = 0.0;  // the QP's phases
  long not_ok = 0, ipopt_failed = 0;
  scv::control::qp::IpoptQpSolver ipopt_solver(1e-8);
  for (int r = 0; r < repeat; ++r) {
    scv::control::LmpcController c(ctx, cfg);
    scv::model::VehiclePlant plant(params);
    const int sub = static_cast<int>(std::lround(0.008 / plant.dt()));
    std::vector<scv::control::qp::Problem> problems;
    std::vector<scv::control::qp::Result> results;
    for (int k = 0; k < steps; ++k) {
      scv::control::ControlInput in;
      in.step = k;
      in.t = 0.008 * k;
      in.x = plant.state();
      in.x_ref << 1.0, 0.0, 0.0, 0.0;
      const double c0 = 1e3 * scv::bench::threadCpuMs();
      const auto out = c.step(in);
      step_cpu_us.push_back(1e3 * scv::bench::threadCpuMs() - c0);
      step_us.push_back(1e3 * out.solve_time_ms);
      qp_us.push_back(c.lastResult().timings.total_us);
      setup_sum += c.lastResult().timings.setup_us;
      factor_sum += c.lastResult().timings.factor_us;
      dir_sum += c.lastResult().timings.solve_us;
      total_sum += c.lastResult().timings.total_us;
      iters.push_back(c.lastResult().iterations);
      if (out.status != scv::control::ControllerStatus::kOk && out.status != scv::control::ControllerStatus::kNotReady)
        ++not_ok;
      if (ipopt) {
        problems.push_back(c.lastProblem());
        results.push_back(c.lastResult());
      }
      for (int s = 0; s < sub; ++s) plant.step(out.u);
    }
    for (std::size_t k = 0; k < problems.size(); ++k) {
      const auto ref = ipopt_solver.solve(problems[k]);
      if (!ref.solved) {
        ++ipopt_failed;
        continue;
      }
      ipopt_us.push_back(ref.wall_us);
      ipopt_iters.push_back(ref.iterations);
      ratio.push_back(ref.wall_us / std::max(results[k].timings.total_us, 1e-3));
      worst_obj_rel =
          std::max(worst_obj_rel, std::fabs(results[k].objective - ref.objective) / (1.0 + std::fabs(ref.objective)));
      worst_z = std::max(worst_z, (results[k].z - ref.z).lpNorm<Eigen::Infinity>());
    }
  }
  std::printf("lmpc, 1 m step, N = %d (%d QP variables), %d steps x %d runs, %s start, cpu %d\n", horizon, 2 * horizon,
              steps, repeat, cold ? "cold" : "warm", cpu);
  row("step (ours), wall", step_us);
  row("step (ours), CPU", step_cpu_us);
  row("qp (ours), wall", qp_us);
  std::printf("%-22s mean %.1f  max %.0f   steps not ok: %ld\n", "iterations (ours)",
              iters.empty() ? 0.0 : [&] { double s = 0; for (double v : iters) s += v; return s / iters.size(); }(),
              iters.empty() ? 0.0 : *std::max_element(iters.begin(), iters.end()), not_ok);
  const double n_steps = static_cast<double>(qp_us.size());
  std::printf("%-22s setup %.1f  factor %.1f  directions %.1f  other %.1f us per solve (mean)\n", "qp phases (ours)",
              setup_sum / n_steps, factor_sum / n_steps, dir_sum / n_steps,
              (total_sum - setup_sum - factor_sum - dir_sum) / n_steps);
  if (ipopt) {
    row("qp (Ipopt), wall", ipopt_us);
    double s = 0;
    for (double v : ipopt_iters) s += v;
    std::printf("%-22s mean %.1f  max %.0f   failed: %ld\n", "iterations (Ipopt)",
                ipopt_iters.empty() ? 0.0 : s / ipopt_iters.size(),
                ipopt_iters.empty() ? 0.0 : *std::max_element(ipopt_iters.begin(), ipopt_iters.end()), ipopt_failed);
    std::printf("%-22s p50 %.1f  min %.1f   (per QP: Ipopt time / ours)\n", "ratio Ipopt/ours", percentile(ratio, 50),
                ratio.empty() ? 0.0 : *std::min_element(ratio.begin(), ratio.end()));
    std::printf("%-22s objective %.1e (relative)  solution %.1e rad (inf-norm)\n", "max disagreement", worst_obj_rel,
                worst_z);
  }
  return 0;
}
