// Integrator throughput: simulated seconds per wall second of VehiclePlant at the default 0.5 ms
// step (4-5 right-hand-side evaluations per step), rates per wall second (UseRealTime). Reported in
// docs/performance.md.
//   build/bin/scv_bench_integrator --benchmark_min_time=2
#include <benchmark/benchmark.h>

#include <cmath>

#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

namespace {
using scv::model::Vec2;

// 1 simulated second of a fin/cavitator pattern that drives the vehicle into and out of contact,
// with the input changing every 8 ms (a control period) as in closed loop.
void runSecond(benchmark::State& state, bool contact) {
  scv::model::VehicleParams p;
  const Vec2 trim = scv::model::trimInput(scv::model::buildLpvModel(p));
  const int steps = static_cast<int>(std::lround(1.0 / p.dt));
  double simulated = 0.0;
  for (auto _ : state) {
    scv::model::VehiclePlant plant(p);
    Vec2 u = trim;
    for (int k = 0; k < steps; ++k) {
      if (k % 16 == 0 && contact) u = trim + Vec2(0.02 * std::sin(0.05 * k), -0.01 * std::cos(0.03 * k));
      plant.step(u);
    }
    benchmark::DoNotOptimize(plant.state());
    simulated += steps * p.dt;
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
void BM_PlantTrimmedCruise(benchmark::State& s) { runSecond(s, false); }
void BM_PlantWithContact(benchmark::State& s) { runSecond(s, true); }
}  // namespace

BENCHMARK(BM_PlantTrimmedCruise)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PlantWithContact)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
