// Per-step solve time of the online LMI problem over the 1 m depth step (lmi-fcv on scv_model's
// nonlinear VehiclePlant, in-process, no DDS), for N = 3, 4, 6, 8, and CSDP on the same instances
// in the same run. Prints one table (figures for docs/performance.md).
//   build/bin/bench_sdp_lmi_step [--csdp-every K] [--steps S] [--horizons 3,4,6,8] [--warm | --cold]
//                                [--gap TOL] [--log] [--presolve-every K] [--no-split] [--split-every K]
//                                [--budget MS] [--lanes auto|portable|off] [--cpu K] [--csdp-interleaved]
//                                [--phases]
// CSDP solves the collected instances (every K-th step's lastSdp()) after the controller's loop, in
// the same run: between two control steps its ~40-200 ms of work would evict the controller's
// data from the caches, which the controller in the mpc service does not share (measured: N = 3
// p99 +10 %). --csdp-interleaved solves each right after its step, as before 2026-12-20.
// --cpu K: pins the process to CPU K first (this 2-vCPU VM's CPUs differ in speed by up to 25 %).
// --presolve-every K: every K-th step's SDP (lastSdp(), the paper's 12 LMIs) is also solved cold by
// our IPM with the arrow presolve off and on (SolverOptions::compress_arrows): iterations, thread
// CPU per iteration and the objectives' agreement, on the same instances.
// --warm / --cold: mpc.lmi.warm_start on / off (default: the controller's default); --gap: the
// controller's gap_tolerance; --log: one line per step (status, iterations, times, du, cost).
// --budget MS: mpc.lmi.time_budget_ms (default 0: off, every solve runs to its tolerance). With a
// budget the steps that exceed it time out and apply the certified terminal law, as in real time
// (the plant then follows those commands); the statuses column counts them.
// --lanes: mpc.lmi.lanes (the IPM's vertex lanes; bitwise the same solves, different speed).
// --no-split: mpc.lmi.eq30_split off (the online solve on the paper's eq. 30 blocks, choice 18).
// --split-every K: every K-th step's normalised online problem (the controller's history) is also
// solved cold in both eq. 30 forms (paper's, split) with the controller's settings: iterations,
// thread CPU per iteration and the objectives' agreement, on the same instances.
// --phases: per N, where the controller's solves spent their time, by the solver's phases
// (SolverResult::timings summed over the steps, docs/solver.md): microseconds per iteration for the
// iteration's phases, per solve for the others, and each phase's share of the solves' time.
// "ours" is the controller's step (LmiController::step: build, solve(s), recovery): its wall time
// and, on the second line, its thread CPU time.
#include <sched.h>
#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "bench_stats.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"
#include "scv/model/plant.hpp"
#include "scv/sdp/csdp_reference.hpp"
#include "scv/sdp/ipm_solver.hpp"

namespace {

using scv::bench::percentile;
using scv::bench::threadCpuMs;

// --phases: the solver's phase profile of the summed timings t.
void printPhases(const scv::sdp::PhaseTimings& t) {
  using T = scv::sdp::PhaseTimings;
  const double total = t.total(), its = std::max(t.iterations, 1), solves = std::max(t.solves, 1);
  std::printf("    solver phases, %d solves, %d iterations, %.3f ms per solve:\n", t.solves, t.iterations,
              1e3 * total / solves);
  const struct {
    const char* name;
    double T::*field;
    bool per_iteration;
  } rows[] = {{"prepare", &T::prepare, false},
              {"start", &T::start, false},
              {"factorize", &T::factorize, true},
              {"residuals", &T::residuals, true},
              {"termination", &T::termination, true},
              {"schur", &T::schur, true},
              {"schur_factorize", &T::schur_factorize, true},
              {"predictor", &T::predictor, true},
              {"corrector", &T::corrector, true},
              {"step_lengths", &T::step_lengths, true},
              {"update", &T::update, true},
              {"finish", &T::finish, false}};
  for (const auto& row : rows) {
    const double s = t.*row.field;
    std::printf("      %-16s %8.2f us per %-9s %5.1f %%\n", row.name, 1e6 * s / (row.per_iteration ? its : solves),
                row.per_iteration ? "iteration" : "solve", total > 0.0 ? 100.0 * s / total : 0.0);
  }
}

}  // namespace

int main(int argc, char** argv) {
  int csdp_every = 5, steps = 125, presolve_every = 0, split_every = 0;
  bool warm = scv::control::LmiControllerConfig{}.warm_start, log = false;
  bool split = scv::control::LmiControllerConfig{}.eq30_split;
  double gap = scv::control::LmiControllerConfig{}.gap_tolerance;
  double budget_ms = 0.0;
  std::string lanes = scv::control::LmiControllerConfig{}.lanes;
  std::vector<int> horizons = {3, 4, 6, 8};
  bool csdp_interleaved = false, phases = false;
  int cpu = -1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--csdp-every" && i + 1 < argc)
      csdp_every = std::atoi(argv[++i]);
    else if (a == "--steps" && i + 1 < argc)
      steps = std::atoi(argv[++i]);
    else if (a == "--warm")
      warm = true;
    else if (a == "--cold")
      warm = false;
    else if (a == "--log")
      log = true;
    else if (a == "--csdp-interleaved")
      csdp_interleaved = true;
    else if (a == "--phases")
      phases = true;
    else if (a == "--cpu" && i + 1 < argc)
      cpu = std::atoi(argv[++i]);
    else if (a == "--no-split")
      split = false;
    else if (a == "--split-every" && i + 1 < argc)
      split_every = std::atoi(argv[++i]);
    else if (a == "--gap" && i + 1 < argc)
      gap = std::atof(argv[++i]);
    else if (a == "--budget" && i + 1 < argc)
      budget_ms = std::atof(argv[++i]);
    else if (a == "--lanes" && i + 1 < argc) {
      lanes = argv[++i];
      if (lanes != "auto" && lanes != "portable" && lanes != "off") {
        std::fprintf(stderr, "--lanes: expected auto, portable or off, got '%s'\n", lanes.c_str());
        return 2;
      }
    } else if (a == "--presolve-every" && i + 1 < argc)
      presolve_every = std::atoi(argv[++i]);
    else if (a == "--horizons" && i + 1 < argc) {
      horizons.clear();
      std::stringstream ss(argv[++i]);
      std::string t;
      while (std::getline(ss, t, ',')) horizons.push_back(std::atoi(t.c_str()));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--csdp-every K] [--steps S] [--horizons 3,4,6,8] [--warm | --cold] [--gap TOL] [--log] "
                   "[--presolve-every K] [--no-split] [--split-every K] [--budget MS] [--lanes auto|portable|off] "
                   "[--cpu K] [--csdp-interleaved] [--phases]\n",
                   argv[0]);
      return 2;
    }
  }
  const scv::model::VehicleParams params = scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml");
  scv::control::ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(params), 0.008);
  ctx.V = params.V;
  if (cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(cpu, &set);
    if (sched_setaffinity(0, sizeof(set), &set) != 0) {
      std::fprintf(stderr, "--cpu %d: sched_setaffinity failed\n", cpu);
      return 2;
    }
  }
  std::printf(
      "# 1 m depth step, lmi-fcv, %d control steps, CSDP on every %d-th step's SDP (%s), warm start %s, eq30 split %s, "
      "lanes %s%s\n",
      steps, csdp_every, csdp_interleaved ? "interleaved" : "after the loop", warm ? "on" : "off", split ? "on" : "off",
      lanes.c_str(), cpu >= 0 ? (", cpu " + std::to_string(cpu)).c_str() : "");
  std::printf("%-3s %6s %5s | %8s %8s %8s %6s | %8s %8s %8s | %6s %6s | %s\n", "N", "blocks", "vars", "p50 ms",
              "p99 ms", "max ms", "iters", "csdp p50", "csdp p99", "csdp max", "ratio", "agree",
              "statuses (ours / csdp)");
  for (int N : horizons) {
    scv::control::LmiControllerConfig cfg;
    cfg.horizon = N;
    cfg.time_budget_ms = budget_ms;
    cfg.warm_start = warm;
    cfg.gap_tolerance = gap;
    cfg.eq30_split = split;
    cfg.lanes = lanes;
    scv::control::LmiController c(scv::control::LmiController::Kind::kFcv, ctx, cfg);
    scv::model::VehiclePlant plant(params);
    const int sub = static_cast<int>(std::lround(0.008 / plant.dt()));
    std::vector<double> ours, ours_sub, csdp, iters, ours_cpu, csdp_cpu;
    std::map<std::string, int> st_ours, st_csdp;
    scv::sdp::PhaseTimings phase_sum;  // --phases: the controller's solves, all steps
    double worst_rel = 0.0;
    double last_outside = 0.0;  // closed-loop effect of the solver settings: 2 % settling time
    // --presolve-every: [0] presolve off, [1] on
    double pre_iters[2] = {0, 0}, pre_cpu[2] = {0, 0}, pre_agree = 0.0;
    int pre_n = 0;
    std::map<std::string, int> pre_st[2];
    // --split-every: [0] the paper's eq. 30, [1] the split
    const scv::control::LmiOnlineProblem forms[2] = {
        scv::control::LmiOnlineProblem(ctx.model, cfg, ctx.V),
        scv::control::LmiOnlineProblem(ctx.model, cfg, ctx.V, scv::control::LmiOnlineProblem::Eq30Form::kSplit)};
    double split_iters[2] = {0, 0}, split_cpu[2] = {0, 0}, split_agree = 0.0;
    int split_n = 0;
    std::map<std::string, int> split_st[2];
    // CSDP's instances: the step's SDP, our objective and our wall time on it
    struct Instance {
      scv::sdp::SdpProblem sdp;
      double our_objective, our_ms;
      int step;
      std::string our_status;
    };
    int worst_step = -1;
    std::string worst_status;
    std::vector<Instance> instances;
    auto solveCollected = [&]() {
      for (const Instance& in : instances) {
        const double t0 = threadCpuMs();
        const scv::sdp::CsdpResult ref = scv::sdp::solveWithCsdp(in.sdp);
        csdp_cpu.push_back(threadCpuMs() - t0);  // includes CSDP's file read (small)
        csdp.push_back(ref.solve_time_ms);
        ours_sub.push_back(in.our_ms);
        ++st_csdp[ref.return_code == 0 ? "success" : ref.return_code == 3 ? "partial" : "other"];
        const double rel =
            std::fabs(ref.primal_objective - in.our_objective) / std::max(1.0, std::fabs(ref.primal_objective));
        if (ref.return_code == 0 && rel > worst_rel) {
          worst_rel = rel;
          worst_step = in.step;
          worst_status = in.our_status;
        }
      }
      instances.clear();
    };
    for (int k = 0; k < steps; ++k) {
      scv::control::ControlInput in;
      in.step = k;
      in.x = plant.state();
      in.x_ref << 1.0, 0.0, 0.0, 0.0;
      const double cpu0 = threadCpuMs();
      const scv::control::ControlOutput out = c.step(in);
      // the controller's whole step (build, normalisation, solve(s), recovery) in thread CPU time
      ours_cpu.push_back(threadCpuMs() - cpu0);
      for (int s = 0; s < sub; ++s) plant.step(out.u);
      if (std::fabs(plant.state()[0] - 1.0) > 0.02) last_outside = (k + 1) * 0.008;
      const auto& r = c.lastResult();
      ours.push_back(out.solve_time_ms);
      iters.push_back(r.iterations);
      ++st_ours[scv::sdp::toString(r.status)];
      phase_sum += r.timings;
      if (log)
        std::printf("  step %3d %-13s iters %2d wall %.3f cpu %.3f ms du %+.9e %+.9e cost %.9e\n", k,
                    scv::sdp::toString(r.status), r.iterations, out.solve_time_ms, ours_cpu.back(),
                    out.u[0] - ctx.model.u_trim[0], out.u[1] - ctx.model.u_trim[1], r.primal_objective);
      if (presolve_every > 0 && k % presolve_every == 0 && c.lastSdp()) {
        scv::sdp::SolverOptions so;  // the controller's settings (lmi_controller.cpp), cold
        so.max_iterations = std::max(cfg.max_iterations, 100);
        so.gap_tolerance = so.feasibility_tolerance = gap;
        so.dual_feasibility_tolerance = std::max(gap, 1e-5);
        so.max_step_fraction = 0.99;
        double obj[2] = {0, 0};
        for (int on = 0; on < 2; ++on) {
          so.compress_arrows = on == 1;
          const double t0 = threadCpuMs();
          const scv::sdp::SolverResult pr = scv::sdp::IpmSolver(so).solve(*c.lastSdp());
          pre_cpu[on] += threadCpuMs() - t0;
          pre_iters[on] += pr.iterations;
          ++pre_st[on][scv::sdp::toString(pr.status)];
          obj[on] = pr.primal_objective;
        }
        pre_agree = std::max(pre_agree, std::fabs(obj[1] - obj[0]) / std::max(1.0, std::fabs(obj[0])));
        ++pre_n;
      }
      if (split_every > 0 && k % split_every == 0) {
        const std::vector<Eigen::Vector4d> h = c.lastHistory();
        const double sigma = forms[0].normalization(h[0], {h.begin() + 1, h.end()});
        std::vector<Eigen::Vector4d> past_n(h.begin() + 1, h.end());
        for (auto& p : past_n) p /= sigma;
        scv::sdp::SolverOptions so;  // the controller's settings (lmi_controller.cpp), cold
        so.max_iterations = std::max(cfg.max_iterations, 100);
        so.gap_tolerance = so.feasibility_tolerance = gap;
        so.dual_feasibility_tolerance = std::max(gap, 1e-5);
        so.max_step_fraction = 0.99;
        so.compress_arrows = true;
        so.gap_offset = 1.0 / (sigma * sigma);
        double obj[2] = {0, 0};
        for (int f = 0; f < 2; ++f) {
          const scv::sdp::SdpProblem sp = forms[f].build(h[0] / sigma, past_n);
          const double t0 = threadCpuMs();
          const scv::sdp::SolverResult sr = scv::sdp::IpmSolver(so).solve(sp);
          split_cpu[f] += threadCpuMs() - t0;
          split_iters[f] += sr.iterations;
          ++split_st[f][scv::sdp::toString(sr.status)];
          obj[f] = sr.primal_objective;
        }
        // relative in the paper's scaling (the stopping rule's: |diff| / (1 + |cost|), cost = sigma^2 obj)
        split_agree = std::max(split_agree,
                               sigma * sigma * std::fabs(obj[1] - obj[0]) / (1.0 + sigma * sigma * std::fabs(obj[0])));
        ++split_n;
      }
      if (csdp_every > 0 && k % csdp_every == 0 && c.lastSdp()) {
        instances.push_back({*c.lastSdp(), r.primal_objective, ours.back(), k, scv::sdp::toString(r.status)});
        if (csdp_interleaved) solveCollected();
      }
    }
    solveCollected();
    std::string sts;
    for (const auto& [k, v] : st_ours) sts += k + "=" + std::to_string(v) + " ";
    sts += "/ ";
    for (const auto& [k, v] : st_csdp) sts += k + "=" + std::to_string(v) + " ";
    std::printf("%-3d %6d %5d | %8.3f %8.3f %8.3f %6.0f | %8.3f %8.3f %8.3f | %6.1f %6.0e | %s\n", N,
                c.solvedProblem().numLmis(), c.solvedProblem().numDecisionVariables(), percentile(ours, 50),
                percentile(ours, 99), percentile(ours, 100), percentile(iters, 50), percentile(csdp, 50),
                percentile(csdp, 99), percentile(csdp, 100), percentile(csdp, 50) / percentile(ours_sub, 50), worst_rel,
                sts.c_str());
    std::printf(
        "    thread CPU time: ours p50 %.3f p99 %.3f max %.3f ms | csdp (incl. its file read) p50 %.3f max %.3f ms | "
        "ratio %.1f | iters p99 %.0f max %.0f\n",
        percentile(ours_cpu, 50), percentile(ours_cpu, 99), percentile(ours_cpu, 100), percentile(csdp_cpu, 50),
        percentile(csdp_cpu, 100), percentile(csdp_cpu, 50) / percentile(ours_cpu, 50), percentile(iters, 99),
        percentile(iters, 100));
    if (pre_n > 0) {
      std::string st[2];
      for (int on = 0; on < 2; ++on)
        for (const auto& [k, v] : pre_st[on]) st[on] += k + "=" + std::to_string(v) + " ";
      std::printf(
          "    arrow presolve, %d cold solves of the paper's SDP: off %.1f iters, %.3f ms CPU/iter (%s) | on %.1f "
          "iters, "
          "%.3f ms CPU/iter (%s) | objectives agree %.0e\n",
          pre_n, pre_iters[0] / pre_n, pre_cpu[0] / pre_iters[0], st[0].c_str(), pre_iters[1] / pre_n,
          pre_cpu[1] / pre_iters[1], st[1].c_str(), pre_agree);
    }
    if (split_n > 0) {
      std::string st[2];
      for (int f = 0; f < 2; ++f)
        for (const auto& [k, v] : split_st[f]) st[f] += k + "=" + std::to_string(v) + " ";
      std::printf(
          "    eq30 split, %d cold solves of the normalised problem: paper's %.1f iters, %.3f ms CPU/iter (%s) | "
          "split %.1f iters, %.3f ms CPU/iter (%s) | objectives agree %.0e (relative, paper's scaling)\n",
          split_n, split_iters[0] / split_n, split_cpu[0] / split_iters[0], st[0].c_str(), split_iters[1] / split_n,
          split_cpu[1] / split_iters[1], st[1].c_str(), split_agree);
    }
    if (worst_step >= 0)
      std::printf("    agreement with CSDP (success only): worst %.1e relative at step %d (ours %s)\n", worst_rel,
                  worst_step, worst_status.c_str());
    if (phases) printPhases(phase_sum);
    std::printf("    closed loop: 2 %% settling time %.3f s, final depth %.9f m\n", last_outside, plant.state()[0]);
    std::fflush(stdout);
  }
  return 0;
}
