// scvbench perf [SCENARIO.yaml] [--duration S] [--rt-duration S] [--out DIR] [--domain N]
// The DDS bench's performance figures (docs/performance.md, "Bench (DDS)"):
//   lockstep speed     simulated s per wall s of the clocked loop, all four processes
//   per-hop latency    p50/p99 of sensor(k) -> command(k) and command(k) -> actuator(k), lockstep,
//                      seen at the recorder (includes the controller's / actuator model's step)
//   real-time jitter   p50/p99 of |period interval - T| and of the wake-up latency, per service
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "command.hpp"
#include "scv/common/csv.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/hil/metrics.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/supervisor/bench_map.hpp"
#include "scv/supervisor/run_bench.hpp"

namespace fs = std::filesystem;

namespace {

// Column `col` of one of the run's all-numeric timing files.
std::vector<double> column(const fs::path& p, const std::string& col) {
  return scv::common::readCsv(p.string(), {col}).columnValues(col);
}

double pct(const std::vector<double>& v, double p) { return scv::hil::percentile(v, p).value_or(NAN); }

int perfCommand(const std::vector<std::string>& args) {
  std::string scenario = std::string(SCV_SOURCE_DIR) + "/config/scenarios/step.yaml";
  double duration = 5.0, rt_duration = 2.0;
  std::string out = "runs/perf";
  std::optional<int> domain;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto next = [&]() -> std::string { return i + 1 < args.size() ? args[++i] : std::string(); };
    try {
      if (a == "--duration")
        duration = std::stod(next());
      else if (a == "--rt-duration")
        rt_duration = std::stod(next());
      else if (a == "--out")
        out = next();
      else if (a == "--domain")
        domain = std::stoi(next());
      else if (a == "--help" || a == "-h") {
        std::cout << "usage: scvbench perf [SCENARIO.yaml] [--duration S] [--rt-duration S] [--out DIR] [--domain N]\n";
        return scv::cli::kExitOk;
      } else if (!a.empty() && a[0] != '-')
        scenario = a;
      else
        throw std::invalid_argument(a);
    } catch (const std::exception&) {
      std::cerr << "scvbench perf: bad argument '" << a << "'\n";
      return scv::cli::kExitBadInput;
    }
  }

  scv::supervisor::RunOptions lock;
  lock.scenario = scenario;
  lock.bin_dir = scv::supervisor::serviceBinDir();
  lock.mode = "lockstep";
  lock.sets = {"duration_s=" + std::to_string(duration)};
  lock.out_dir = out + "/lockstep";
  lock.domain = domain;
  lock.progress = false;
  auto r1 = scv::supervisor::runBench(lock, std::cerr);
  if (r1.exit_code != 0) return r1.exit_code;

  scv::supervisor::RunOptions rt = lock;
  rt.mode = "realtime";
  rt.sets = {"duration_s=" + std::to_string(rt_duration)};
  rt.out_dir = out + "/realtime";
  auto r2 = scv::supervisor::runBench(rt, std::cerr);
  if (r2.exit_code != 0) return r2.exit_code;

  std::cout << std::fixed << std::setprecision(1);
  std::cout << "lockstep: " << duration << " s simulated in " << std::setprecision(3) << r1.loop_wall_s << " s wall -> "
            << std::setprecision(1) << duration / r1.loop_wall_s
            << " simulated s per wall s (4 service processes + supervisor)\n";
  const fs::path hop = fs::path(lock.out_dir) / scv::supervisor::run_file::kHopLatency;
  for (const char* c : {"sensor_to_command_us", "command_to_actuator_us"}) {
    auto v = column(hop, c);
    std::cout << "hop " << c << ": p50 " << pct(v, 50) << " us, p99 " << pct(v, 99) << " us (n = " << v.size() << ")\n";
  }
  const auto sc = scv::hil::loadScenario(scenario);
  for (const auto& w : scv::supervisor::kWiring) {
    const char* s = w.service;
    const double T_us = 1e6 * (w.every_control_period ? sc.control_period_s : sc.tickPeriod());
    const fs::path p = fs::path(rt.out_dir) / scv::dds::periodLogFile(s);
    auto interval = column(p, "interval_us");
    std::vector<double> jitter;
    for (double x : interval)
      if (x > 0) jitter.push_back(std::abs(x - T_us));
    auto wake = column(p, "wake_latency_us");
    std::cout << "realtime " << s << ": period jitter |dt - T| p50 " << pct(jitter, 50) << " us, p99 "
              << pct(jitter, 99) << " us; wake-up latency p50 " << pct(wake, 50) << " us, p99 " << pct(wake, 99)
              << " us (n = " << wake.size() << ")\n";
  }
  std::cout << "deadline misses (realtime run): see " << rt.out_dir << "/summary.json\n";
  return scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("perf", "measures the DDS bench: lockstep speed, per-hop latency, real-time jitter", &perfCommand);
