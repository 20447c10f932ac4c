#include <gtest/gtest.h>

#include <cmath>

#include "scv/faults/appliers.hpp"

using namespace scv::faults;

namespace {
FaultSpec spec(const std::string& id, const std::string& kind, const std::string& target, double start,
               std::optional<double> dur = std::nullopt, std::map<std::string, double> p = {}) {
  FaultSpec s{id, kind, target, start, dur, std::move(p)};
  return s;
}
// A clean ramp reading: channel c at t is (c + 1) * t.
struct Frame {
  std::array<double, 4> v;
  std::array<bool, 4> ok{true, true, true, true};
};
Frame clean(double t) { return Frame{{1 * t, 2 * t, 3 * t, 4 * t}}; }
constexpr double kT = 0.008;
}  // namespace

TEST(SensorFaults, NoFaultLeavesReadingsUntouched) {
  SensorFaultApplier a({spec("x", "comm.drop", "sensor", 0.0)}, 1);  // other classes are ignored
  EXPECT_TRUE(a.schedule().faults().empty());
  for (int k = 0; k < 10; ++k) {
    Frame f = clean(k * kT);
    a.apply(k * kT, f.v, f.ok);
    EXPECT_EQ(f.v, clean(k * kT).v);
  }
}

TEST(SensorFaults, BiasAndDriftOffsetOnlyTheirChannelWhileActive) {
  SensorFaultApplier a({spec("b", "sensor.bias", "z", 0.1, 0.1, {{"offset", 0.5}}),
                        spec("d", "sensor.drift", "q", 0.1, std::nullopt, {{"rate", 2.0}})},
                       1);
  for (double t : {0.05, 0.1, 0.15, 0.25}) {
    Frame f = clean(t);
    a.apply(t, f.v, f.ok);
    const Frame c = clean(t);
    EXPECT_DOUBLE_EQ(f.v[0], c.v[0] + (t >= 0.1 && t < 0.2 ? 0.5 : 0.0)) << t;
    EXPECT_DOUBLE_EQ(f.v[1], c.v[1]);
    EXPECT_DOUBLE_EQ(f.v[2], c.v[2]);
    EXPECT_NEAR(f.v[3], c.v[3] + (t >= 0.1 ? 2.0 * (t - 0.1) : 0.0), 1e-12) << t;
  }
}

TEST(SensorFaults, NoiseScaleMultipliesTheNoiseComponentAndTheEmulatorsStd) {
  SensorFaultApplier a({spec("n", "sensor.noise_scale", "w", 0.0, std::nullopt, {{"factor", 4.0}})}, 1);
  EXPECT_DOUBLE_EQ(a.noiseScale(1, 0.0), 4.0);
  EXPECT_DOUBLE_EQ(a.noiseScale(0, 0.0), 1.0);
  std::array<double, 4> noise{0.01, 0.02, 0.03, 0.04};
  Frame f = clean(1.0);
  for (int c = 0; c < 4; ++c) f.v[c] += noise[c];
  a.apply(1.0, f.v, f.ok, &noise);
  EXPECT_DOUBLE_EQ(f.v[1], 2.0 + 4.0 * 0.02);  // truth + factor * noise
  EXPECT_DOUBLE_EQ(f.v[0], 1.0 + 0.01);
}

TEST(SensorFaults, StuckHoldsTheLastReadingBeforeTheFaultOrTheGivenValue) {
  SensorFaultApplier a({spec("s1", "sensor.stuck", "theta", 0.1, 0.1),
                        spec("s2", "sensor.stuck", "w", 0.1, std::nullopt, {{"value", -7.0}})},
                       1);
  double before = 0.0;
  for (int k = 0; k < 30; ++k) {
    const double t = k * kT;
    Frame f = clean(t);
    a.apply(t, f.v, f.ok);
    if (t < 0.1) {
      before = f.v[2];
      EXPECT_DOUBLE_EQ(f.v[1], 2 * t);
    } else if (t < 0.2) {
      EXPECT_DOUBLE_EQ(f.v[2], before) << t;
      EXPECT_TRUE(f.ok[2]);
    } else {
      EXPECT_DOUBLE_EQ(f.v[2], 3 * t);  // released
    }
    if (t >= 0.1) {
      EXPECT_DOUBLE_EQ(f.v[1], -7.0);
    }
  }
  EXPECT_DOUBLE_EQ(before, 3 * 12 * kT);  // the sample at t = 0.096
}

TEST(SensorFaults, DropoutInvalidatesAndNanKeepsTheValidFlag) {
  SensorFaultApplier a({spec("d", "sensor.dropout", "z", 0.0), spec("n", "sensor.nan", "q", 0.0)}, 1);
  Frame f = clean(0.5);
  a.apply(0.5, f.v, f.ok);
  EXPECT_FALSE(f.ok[0]);
  EXPECT_TRUE(std::isnan(f.v[0]));
  EXPECT_TRUE(f.ok[3]);  // the dangerous case: a NaN flagged valid
  EXPECT_TRUE(std::isnan(f.v[3]));
  EXPECT_TRUE(f.ok[1] && f.ok[2]);
}

TEST(SensorFaults, SpikesHitAboutTheGivenFractionWithTheGivenAmplitude) {
  SensorFaultApplier a(
      {spec("sp", "sensor.spikes", "z", 0.0, std::nullopt, {{"probability", 0.2}, {"amplitude", 3.0}})}, 42);
  const int n = 5000;
  int hits = 0, up = 0;
  for (int k = 0; k < n; ++k) {
    Frame f = clean(k * kT);
    a.apply(k * kT, f.v, f.ok);
    const double d = f.v[0] - k * kT;
    if (std::abs(d) > 1e-9) {
      ++hits;
      EXPECT_NEAR(std::abs(d), 3.0, 1e-9);
      up += d > 0;
    }
  }
  // Binomial(5000, 0.2): sd = 28.3; 5 sd bounds make a false failure practically impossible.
  EXPECT_NEAR(hits, 0.2 * n, 5 * 28.3);
  EXPECT_NEAR(up, hits / 2.0, 5 * std::sqrt(hits * 0.25));
}

TEST(SensorFaults, LatencyReportsTheReadingOfDelayAgoAndNothingBeforeThereIsOne) {
  SensorFaultApplier a({spec("l", "sensor.latency", "z", 0.0, std::nullopt, {{"delay_s", 0.024}})}, 1);
  for (int k = 0; k < 20; ++k) {
    const double t = k * kT;
    Frame f = clean(t);
    a.apply(t, f.v, f.ok);
    if (k < 3) {
      EXPECT_FALSE(f.ok[0]) << k;
    } else {
      EXPECT_TRUE(f.ok[0]);
      EXPECT_DOUBLE_EQ(f.v[0], (k - 3) * kT) << k;  // 3 samples = 24 ms old
    }
    EXPECT_DOUBLE_EQ(f.v[1], 2 * t);
  }
}

TEST(SensorFaults, SameSeedSameOutputDifferentSeedDifferentOutput) {
  auto run = [](uint64_t seed) {
    SensorFaultApplier a({spec("sp", "sensor.spikes", "w", 0.0, std::nullopt, {{"probability", 0.3}}),
                          spec("dr", "sensor.dropout", "q", 0.0, std::nullopt, {{"probability", 0.3}})},
                         seed);
    std::vector<double> out;
    for (int k = 0; k < 500; ++k) {
      Frame f = clean(k * kT);
      a.apply(k * kT, f.v, f.ok);
      out.push_back(f.v[1]);
      out.push_back(f.ok[3] ? 1.0 : 0.0);
    }
    return out;
  };
  EXPECT_EQ(run(7), run(7));
  EXPECT_NE(run(7), run(8));
}

TEST(SensorFaults, AddingAFaultDoesNotShiftAnotherFaultsRandomSequence) {
  const FaultSpec spikes = spec("sp", "sensor.spikes", "w", 0.0, std::nullopt, {{"probability", 0.3}});
  SensorFaultApplier alone({spikes}, 3);
  SensorFaultApplier with({spikes, spec("nz", "sensor.nan", "z", 0.0, std::nullopt, {{"probability", 0.5}})}, 3);
  for (int k = 0; k < 300; ++k) {
    Frame f1 = clean(k * kT), f2 = clean(k * kT);
    alone.apply(k * kT, f1.v, f1.ok);
    with.apply(k * kT, f2.v, f2.ok);
    ASSERT_EQ(f1.v[1], f2.v[1]) << k;
  }
}

TEST(SensorFaults, LiveInjectionAppliesFromTheReceiptTime) {
  SensorFaultApplier a({}, 1);
  FaultCommand cmd;
  cmd.spec = spec("live-1", "bias", "theta", 0.0, 0.012, {{"offset", 1.0}});
  EXPECT_EQ(a.handle(cmd, 0.04).status, CommandResult::Status::kAccepted);
  std::vector<double> offsets;
  for (int k = 4; k < 9; ++k) {
    const double t = k * kT;
    Frame f = clean(t);
    a.apply(t, f.v, f.ok);
    offsets.push_back(f.v[2] - 3 * t);
  }
  EXPECT_NEAR(offsets[0], 0.0, 1e-12);  // t = 0.032, before the command arrived
  EXPECT_NEAR(offsets[1], 1.0, 1e-12);  // t = 0.040, received
  EXPECT_NEAR(offsets[2], 1.0, 1e-12);  // t = 0.048
  EXPECT_NEAR(offsets[3], 0.0, 1e-12);  // t = 0.056, after the end (0.052)
}
