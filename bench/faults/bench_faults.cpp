// Cost of the fault appliers and detectors per call, to show they are negligible against the 8 ms
// control period (figures in docs/faults.md).
#include <benchmark/benchmark.h>

#include "scv/faults/appliers.hpp"
#include "scv/faults/detectors.hpp"

using namespace scv::faults;

namespace {
std::vector<FaultSpec> sensorFaults() {
  return {FaultSpec{"b", "sensor.bias", "z", 0.0, std::nullopt, {}},
          FaultSpec{"s", "sensor.spikes", "q", 0.0, std::nullopt, {{"probability", 0.1}}},
          FaultSpec{"l", "sensor.latency", "w", 0.0, std::nullopt, {{"delay_s", 0.024}}},
          FaultSpec{"d", "sensor.dropout", "theta", 0.0, std::nullopt, {{"probability", 0.1}}}};
}
}  // namespace

// Four active sensor faults, one on each channel.
static void BM_SensorFaultApplier(benchmark::State& st) {
  SensorFaultApplier a(sensorFaults(), 1);
  double t = 0.0;
  for (auto _ : st) {
    std::array<double, 4> v{1.0, 0.1, 0.01, 0.2};
    std::array<bool, 4> ok{true, true, true, true};
    a.apply(t, v, ok);
    benchmark::DoNotOptimize(v);
    t += 0.008;
  }
}
BENCHMARK(BM_SensorFaultApplier);

// No fault on the topic: the overhead every sample pays.
static void BM_CommFaultQueueIdle(benchmark::State& st) {
  CommFaultQueue<std::array<double, 8>> q("sensor", {}, 1);
  double t = 0.0;
  for (auto _ : st) {
    q.push({}, t);
    benchmark::DoNotOptimize(q.popReady(t));
    t += 0.008;
  }
}
BENCHMARK(BM_CommFaultQueueIdle);

// Drop, delay, duplicate and reorder active together.
static void BM_CommFaultQueueAllFaults(benchmark::State& st) {
  CommFaultQueue<std::array<double, 8>> q(
      "sensor",
      {FaultSpec{"dr", "comm.drop", "sensor", 0.0, std::nullopt, {{"probability", 0.1}}},
       FaultSpec{"de", "comm.delay", "sensor", 0.0, std::nullopt, {{"delay_s", 0.024}}},
       FaultSpec{"du", "comm.duplicate", "sensor", 0.0, std::nullopt, {{"probability", 0.1}}},
       FaultSpec{"re", "comm.reorder", "sensor", 0.0, std::nullopt, {{"probability", 0.1}}}},
      1);
  double t = 0.0;
  for (auto _ : st) {
    q.push({}, t);
    benchmark::DoNotOptimize(q.popReady(t));
    t += 0.008;
  }
}
BENCHMARK(BM_CommFaultQueueAllFaults);

static void BM_SampleValidator(benchmark::State& st) {
  SampleValidator v;
  double t = 0.0;
  const std::array<bool, 4> ok{true, true, true, true};
  for (auto _ : st) {
    benchmark::DoNotOptimize(v.onSample(t, t, {1.0, 0.1, 0.01, 0.2}, ok));
    t += 0.008;
  }
}
BENCHMARK(BM_SampleValidator);

static void BM_CommandWatchdog(benchmark::State& st) {
  CommandWatchdog w;
  double t = 0.0;
  for (auto _ : st) {
    w.onCommand(t, t, {0.1, -0.03});
    benchmark::DoNotOptimize(w.update(t));
    t += 0.008;
  }
}
BENCHMARK(BM_CommandWatchdog);

BENCHMARK_MAIN();
