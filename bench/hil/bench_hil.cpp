// Google Benchmark of the HIL libraries: per-call cost of the sensor emulator, the actuator model and
// the baseline controller, and the in-process closed loop's speed (simulated seconds per wall second).
//   build/bin/scv_bench_hil            (figures in docs/hil.md)
#include <benchmark/benchmark.h>

#include "scv/control/baseline.hpp"
#include "scv/hil/actuator_model.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/sensor_emulator.hpp"

namespace {

std::string stepScenario() { return std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml"; }

void BM_SensorSample(benchmark::State& st) {
  scv::hil::SensorConfig cfg;
  for (auto& c : cfg.channel) {
    c.noise_std = 0.01;
    c.quantum = 0.001;
  }
  scv::hil::SensorEmulator e(cfg, 1);
  const scv::hil::Vec4 truth(1.0, 0.1, 0.01, -0.02);
  double t = 0;
  for (auto _ : st) benchmark::DoNotOptimize(e.sample(t += 0.008, truth));
}
BENCHMARK(BM_SensorSample);

void BM_ActuatorStep(benchmark::State& st) {
  scv::hil::ActuatorConfig cfg;
  for (auto& c : cfg.channel) {
    c.travel_limit = c.rate_limit = true;
    c.time_constant_s = 0.01;
  }
  scv::hil::ActuatorModel a(cfg);
  int k = 0;
  for (auto _ : st) benchmark::DoNotOptimize(a.step(0.008, scv::hil::Vec2((k++ & 1) ? 0.2 : -0.2, 0.1)));
}
BENCHMARK(BM_ActuatorStep);

void BM_BaselineStep(benchmark::State& st) {
  const auto s = scv::hil::loadScenario(stepScenario());
  scv::control::BaselineController c(scv::hil::controllerContext(s));
  scv::control::ControlInput in;
  in.x_ref = scv::hil::Vec4(1, 0, 0, 0);
  for (auto _ : st) {
    in.x[0] = 0.001 * static_cast<double>(in.step++ % 100);
    benchmark::DoNotOptimize(c.step(in));
  }
}
BENCHMARK(BM_BaselineStep);

void BM_BaselineDesign(benchmark::State& st) {
  const auto ctx = scv::hil::controllerContext(scv::hil::loadScenario(stepScenario()));
  for (auto _ : st) benchmark::DoNotOptimize(scv::control::BaselineController(ctx).gain());
}
BENCHMARK(BM_BaselineDesign)->Unit(benchmark::kMillisecond);

// The 1 s step scenario (125 ticks, 16 RK4 steps each), construction included.
void BM_InProcessStepScenario(benchmark::State& st) {
  const auto s = scv::hil::loadScenario(stepScenario());
  for (auto _ : st) {
    scv::hil::InProcessLoop loop(s);
    loop.run();
    benchmark::DoNotOptimize(loop.ticksDone());
  }
  st.counters["sim_s_per_wall_s"] =
      benchmark::Counter(s.duration_s * static_cast<double>(st.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_InProcessStepScenario)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
