// Per-step time and Ipopt iterations of the nmpc controller over the 1 m depth step (scv_model's
// nonlinear VehiclePlant in process, actuator limits +-0.5 rad and 10 rad/s on both channels, met by
// nmpc's commands, so the plant gets the commands as they are), and the prediction error: at every
// step the plan Ipopt returned is applied open loop to a copy of the plant for the whole horizon
// and the predicted states are compared with the plant's.
//   build/bin/bench_nmpc_step [--cpu K] [--repeat R] [--horizon N] [--substeps S] [--steps K]
//                             [--hessian gauss-newton|limited-memory] [--cold] [--no-limits]
//                             [--smoothing M] [--amplitude M] [--budget MS] [--iterate-on-timeout]
//                             [--no-pred-error] [--trace]
// --cpu K pins the process to CPU K; the figures are pooled over R runs. "step" is
// NmpcController::step (history, fallback law, NLP, command). No time budget (the whole solve)
// unless --budget MS (the real-time reaction: timeout -> the LMI law).
#include <sched.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bench_stats.hpp"
#include "scv/control/nmpc.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"
#include "scv/model/plant.hpp"

namespace {

using scv::bench::percentile;

void row(const char* name, const std::vector<double>& v, const char* unit = "us") {
  std::printf("%-22s p50 %8.1f %s  p99 %8.1f %s  max %8.1f %s  (n = %zu)\n", name, percentile(v, 50), unit,
              percentile(v, 99), unit, v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()), unit, v.size());
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

int main(int argc, char** argv) {
  int cpu = -1, repeat = 3, steps = 125;
  double amplitude = 1.0, budget_ms = 0.0;
  bool limits = true, pred_error = true, trace = false;
  scv::control::NmpcConfig cfg;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() { return i + 1 < argc ? std::atoi(argv[++i]) : 0; };
    if (a == "--cpu")
      cpu = next();
    else if (a == "--repeat")
      repeat = std::max(1, next());
    else if (a == "--horizon")
      cfg.horizon = std::max(1, next());
    else if (a == "--substeps")
      cfg.substeps = std::max(1, next());
    else if (a == "--steps")
      steps = std::max(1, next());
    else if (a == "--hessian" && i + 1 < argc)
      cfg.hessian = argv[++i];
    else if (a == "--smoothing" && i + 1 < argc)
      cfg.contact_smoothing = std::atof(argv[++i]);
    else if (a == "--budget" && i + 1 < argc)
      budget_ms = std::atof(argv[++i]);
    else if (a == "--amplitude" && i + 1 < argc)
      amplitude = std::atof(argv[++i]);
    else if (a == "--trace")
      trace = true;
    else if (a == "--iterate-on-timeout")
      cfg.timeout_reaction = "iterate";
    else if (a == "--cold")
      cfg.warm_start = false;
    else if (a == "--no-limits")
      limits = false;
    else if (a == "--no-pred-error")
      pred_error = false;
    else {
      std::fprintf(stderr,
                   "usage: %s [--cpu K] [--repeat R] [--horizon N] [--substeps S] [--steps K] [--hessian "
                   "gauss-newton|limited-memory] [--cold] [--no-limits] [--smoothing M] [--amplitude M] [--budget MS] "
                   "[--iterate-on-timeout] [--no-pred-error] [--trace]\n",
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
  ctx.params = params;
  if (limits)
    for (auto& c : ctx.limits.channel) c.travel_limit = c.rate_limit = true;
  cfg.time_budget_ms = budget_ms;  // default 0: measure the whole solve

  std::vector<double> step_us, step_cpu_us, iters, err_z, err_x;
  long not_ok = 0, contact_steps = 0, timeouts = 0;
  double settle = -1.0;
  for (int r = 0; r < repeat; ++r) {
    scv::control::NmpcController c(ctx, cfg);
    scv::model::VehiclePlant plant(params);
    const int sub = static_cast<int>(std::lround(0.008 / plant.dt()));
    double last_out = 0.0;
    for (int k = 0; k < steps; ++k) {
      scv::control::ControlInput in;
      in.step = k;
      in.t = 0.008 * k;
      in.x = plant.state();
      in.x_ref << amplitude, 0.0, 0.0, 0.0;
      if (std::fabs(in.x(0) - amplitude) > 0.05 * amplitude) last_out = in.t;
      const double c0 = 1e3 * scv::bench::threadCpuMs();
      const auto out = c.step(in);
      step_cpu_us.push_back(1e3 * scv::bench::threadCpuMs() - c0);
      step_us.push_back(1e3 * out.solve_time_ms);
      iters.push_back(out.iterations);
      if (out.status != scv::control::ControllerStatus::kOk && out.status != scv::control::ControllerStatus::kNotReady)
        ++not_ok;
      if (out.status == scv::control::ControllerStatus::kTimeout) ++timeouts;
      if (pred_error && r == 0 && c.lastSolution().du.size() == 2 * cfg.horizon) {
        // The returned plan, open loop on a copy of the plant, against the prediction of it.
        auto& p = c.predictor();
        p.predict(in.x, c.past(), c.lastSolution().du, ctx.model.u_trim, false);
        if (p.anyContact()) ++contact_steps;
        scv::model::VehiclePlant twin = plant;
        double ez = 0.0, ex = 0.0;
        for (int j = 0; j < cfg.horizon; ++j) {
          const scv::model::Vec2 u = ctx.model.u_trim + c.lastSolution().du.segment<2>(2 * j);
          for (int s = 0; s < sub; ++s) twin.step(u);
          const scv::model::Vec4 e = twin.state() - p.state(j + 1);
          ez = std::max(ez, std::fabs(e(0)));
          ex = std::max(ex, (e.cwiseQuotient(scv::model::Vec4(1.0, 1.0, 1.0, 10.0))).lpNorm<Eigen::Infinity>());
        }
        err_z.push_back(ez);
        if (trace)
          std::printf("k %d status %s it %d ez %.3e z %.3f ipopt %d du0 %.3f %.3f\n", k,
                      scv::control::toString(out.status), out.iterations, ez, in.x(0), c.lastSolution().ipopt_status,
                      c.lastSolution().du(0), c.lastSolution().du(1));
        err_x.push_back(ex);
      }
      for (int s = 0; s < sub; ++s) plant.step(out.u);
    }
    settle = last_out + 0.008;
  }
  std::printf("nmpc, 1 m step, N = %d, %d substeps, hessian %s, %s start, limits %s, %d steps x %d runs, cpu %d\n",
              cfg.horizon, cfg.substeps, cfg.hessian.c_str(), cfg.warm_start ? "warm" : "cold", limits ? "on" : "off",
              steps, repeat, cpu);
  row("step, wall", step_us);
  row("step, CPU", step_cpu_us);
  std::printf("%-22s mean %.1f  p50 %.0f  p99 %.0f  max %.0f   steps not ok: %ld (timeout %ld; budget %.1f ms)\n",
              "Ipopt iterations", mean(iters), percentile(iters, 50), percentile(iters, 99),
              *std::max_element(iters.begin(), iters.end()), not_ok, timeouts, budget_ms);
  std::printf("%-22s %.3f s (last time |z - 1| > 5 cm, + T)\n", "settling (5 %)", settle);
  if (pred_error && !err_z.empty()) {
    std::printf("%-22s z: max %.2e m  p50 %.2e m;  state (q / 10): max %.2e  (%ld of %zu plans touch a wall)\n",
                "prediction error", *std::max_element(err_z.begin(), err_z.end()), percentile(err_z, 50),
                *std::max_element(err_x.begin(), err_x.end()), contact_steps, err_z.size());
  }
  return 0;
}
