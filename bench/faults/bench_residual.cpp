// Cost of the mpc's residual check per control step (figures in docs/faults.md "Performance"):
// the one-step prediction (scv/faults/one_step_prediction.hpp) inside the cavity (a cached ZOH
// model) and in a wall contact (the LPV model sampled by ZOH at the contact's pi: a matrix
// exponential per step), the ResidualMonitor's comparison, and the structured residual that the
// mpc runs (prediction, monitor and sensor-step isolation) per step, without a fault and with a
// sensor step opening and confirming its hypothesis.
#include <benchmark/benchmark.h>

#include "scv/faults/detectors.hpp"
#include "scv/faults/one_step_prediction.hpp"
#include "scv/faults/structured_residual.hpp"
#include "scv/model/params.hpp"

namespace {
// One record() + predictionFor() per iteration, with depth z(k) = dz_per_step * k: the transom's
// offset from the delayed cavity centre is gamma3 = z(k) - z(k-3) = 3 dz_per_step.
void predict(benchmark::State& st, double dz_per_step) {
  const scv::model::VehicleParams p;
  scv::faults::OneStepPrediction pred(p, 0.008, 3);
  const scv::model::Vec2 u(0.099326, -0.032135);
  long k = 0;
  for (auto _ : st) {
    pred.record(k, scv::model::Vec4(dz_per_step * k, 0.0, 0.0, 0.0), u);
    benchmark::DoNotOptimize(pred.predictionFor(k + 1));
    ++k;
  }
}
}  // namespace

// inside the cavity (the cached in-cavity ZOH model)
static void BM_OneStepPredictionInside(benchmark::State& st) { predict(st, 0.0); }
BENCHMARK(BM_OneStepPredictionInside);
// bottom wall contact every step: gamma3 = 0.06 m > Rc - R = 0.039 m (a ZOH matrix exponential per step)
static void BM_OneStepPredictionContact(benchmark::State& st) { predict(st, 0.02); }
BENCHMARK(BM_OneStepPredictionContact);

static void BM_ResidualMonitor(benchmark::State& st) {
  scv::faults::ResidualMonitor m;
  const std::array<double, 4> x{1.0, 0.1, 0.01, 0.2}, p{1.0005, 0.11, 0.0101, 0.21};
  double t = 0.0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(m.update(t, x, p));
    t += 0.008;
  }
}
BENCHMARK(BM_ResidualMonitor);

// check() + record() at rest at trim; step_every > 0: the z reading steps by 5 cm every
// step_every steps (up, then back), so each step opens a hypothesis, copies the prediction and is
// confirmed after persist_samples.
void structured(benchmark::State& st, long step_every) {
  const scv::model::VehicleParams p;
  scv::faults::StructuredResidual r(p, 0.008, 3);
  const scv::model::Vec2 u(0.099326, -0.032135);
  long k = 0;
  for (auto _ : st) {
    const double z = step_every > 0 && (k / step_every) % 2 == 1 ? 0.05 : 0.0;
    const scv::model::Vec4 x(z, 0.0, 0.0, 0.0);
    benchmark::DoNotOptimize(r.check(k * 0.008, k, x));
    r.record(k, x, u);
    ++k;
  }
}
static void BM_StructuredResidualNoFault(benchmark::State& st) { structured(st, 0); }
BENCHMARK(BM_StructuredResidualNoFault);
static void BM_StructuredResidualSensorStepEvery20(benchmark::State& st) { structured(st, 20); }
BENCHMARK(BM_StructuredResidualSensorStepEvery20);

BENCHMARK_MAIN();
