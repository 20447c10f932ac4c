#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "scv/hil/sensor_emulator.hpp"

using scv::hil::SensorConfig;
using scv::hil::SensorEmulator;
using scv::hil::SensorReading;
using scv::hil::Vec4;

namespace {
SensorConfig noisy(double std_z, double bias_z = 0.0) {
  SensorConfig c;
  c.channel[0].noise_std = std_z;
  c.channel[0].bias = bias_z;
  for (int i = 1; i < 4; ++i) c.channel[i].noise_std = 0.01 * i;
  return c;
}
std::vector<double> series(SensorEmulator& e, int n, int ch, const Vec4& truth = Vec4(1.0, 2.0, 0.1, -0.2)) {
  std::vector<double> v;
  for (int k = 0; k < n; ++k) v.push_back(e.sample(0.008 * k, truth).value[ch]);
  return v;
}
}  // namespace

TEST(SensorEmulator, NoiselessChannelReturnsTruthAndTime) {
  SensorEmulator e(SensorConfig{}, 7);
  const SensorReading r = e.sample(0.123, Vec4(1.5, -2.0, 0.01, 0.3));
  EXPECT_EQ(r.t, 0.123);
  EXPECT_EQ(r.value[0], 1.5);
  EXPECT_EQ(r.value[1], -2.0);
  EXPECT_EQ(r.value[2], 0.01);
  EXPECT_EQ(r.value[3], 0.3);
  for (bool v : r.valid) EXPECT_TRUE(v);
}

TEST(SensorEmulator, SameSeedSameNumbersDifferentSeedDifferentNumbers) {
  SensorEmulator a(noisy(0.1), 42), b(noisy(0.1), 42), c(noisy(0.1), 43);
  for (int k = 0; k < 200; ++k) {
    const Vec4 truth(0.01 * k, 0.0, 0.0, 0.0);
    const SensorReading ra = a.sample(k, truth), rb = b.sample(k, truth), rc = c.sample(k, truth);
    for (int ch = 0; ch < 4; ++ch) EXPECT_EQ(ra.value[ch], rb.value[ch]);
    EXPECT_NE(ra.value[0], rc.value[0]);
  }
}

TEST(SensorEmulator, ChannelsHaveIndependentStreams) {
  // Changing another channel's config must not shift channel z's noise sequence.
  SensorConfig c1 = noisy(0.1), c2 = noisy(0.1);
  c2.channel[1].noise_std = 5.0;
  c2.channel[2].dropout_probability = 0.5;
  c2.channel[3].enabled = false;
  SensorEmulator a(c1, 9), b(c2, 9);
  EXPECT_EQ(series(a, 500, 0), series(b, 500, 0));
  // and z's noise is not the same sequence as w's (scaled)
  SensorEmulator d(noisy(0.01), 9);
  const auto z = series(d, 50, 0);
  SensorEmulator e(noisy(0.01), 9);
  const auto w = series(e, 50, 1);
  int equal = 0;
  for (int k = 0; k < 50; ++k) equal += (z[k] - 1.0) == (w[k] - 2.0);
  EXPECT_LT(equal, 3);
}

TEST(SensorEmulator, NoiseHasTheConfiguredMeanStdAndGaussianShape) {
  // N samples: the sample mean has std sigma/sqrt(N), the sample std about sigma/sqrt(2N); the
  // fraction within one sigma is binomial around 0.6827. Bounds are 5 standard errors.
  const int N = 40000;
  const double sigma = 0.05, bias = 0.2, truth = 1.0;
  SensorEmulator e(noisy(sigma, bias), 2024);
  double sum = 0, sum2 = 0;
  int within = 0;
  for (int k = 0; k < N; ++k) {
    const double x = e.sample(0, Vec4(truth, 0, 0, 0)).value[0] - truth;
    sum += x;
    sum2 += x * x;
    within += std::abs(x - bias) < sigma;
  }
  const double mean = sum / N;
  const double sd = std::sqrt(sum2 / N - mean * mean);
  EXPECT_NEAR(mean, bias, 5 * sigma / std::sqrt(N));
  EXPECT_NEAR(sd, sigma, 5 * sigma / std::sqrt(2.0 * N));
  const double p = 0.682689;
  EXPECT_NEAR(static_cast<double>(within) / N, p, 5 * std::sqrt(p * (1 - p) / N));
}

TEST(SensorEmulator, QuantisationRoundsToMultiplesOfTheStep) {
  SensorConfig c;
  c.channel[0].quantum = 0.01;
  c.channel[2].quantum = 0.001;
  c.channel[2].bias = 0.0006;
  SensorEmulator e(c, 1);
  const SensorReading r = e.sample(0, Vec4(0.123456, 0.0, 0.0101, 0.0));
  EXPECT_NEAR(r.value[0], 0.12, 1e-15);
  EXPECT_NEAR(r.value[2], 0.011, 1e-15);  // 0.0101 + 0.0006 = 0.0107 -> 0.011
  // With noise, every value is an integer multiple of the quantum.
  c.channel[0].noise_std = 0.2;
  SensorEmulator n(c, 3);
  for (double v : series(n, 300, 0)) EXPECT_NEAR(v / 0.01, std::round(v / 0.01), 1e-9);
}

TEST(SensorEmulator, InvalidChannelsAreNaNAndFlagged) {
  SensorConfig c;
  c.channel[1].enabled = false;
  SensorEmulator e(c, 1);
  const SensorReading r = e.sample(0, Vec4(std::nan(""), 1.0, 2.0, 3.0));
  EXPECT_FALSE(r.valid[0]);
  EXPECT_TRUE(std::isnan(r.value[0]));  // NaN truth
  EXPECT_FALSE(r.valid[1]);
  EXPECT_TRUE(std::isnan(r.value[1]));  // disabled
  EXPECT_TRUE(r.valid[2]);
  const Vec4 x = scv::hil::stateFromReading(r);
  EXPECT_TRUE(std::isnan(x[0]));
  EXPECT_TRUE(std::isnan(x[1]));
  EXPECT_EQ(x[2], 2.0);
}

TEST(SensorEmulator, DropoutRateMatchesProbability) {
  const int N = 20000;
  const double p = 0.1;
  SensorConfig c;
  c.channel[3].dropout_probability = p;
  SensorEmulator e(c, 5);
  int dropped = 0;
  for (int k = 0; k < N; ++k) dropped += !e.sample(k, Vec4::Zero()).valid[3];
  EXPECT_NEAR(static_cast<double>(dropped) / N, p, 5 * std::sqrt(p * (1 - p) / N));
}

TEST(SensorEmulator, RejectsBadConfig) {
  SensorConfig c;
  c.channel[0].noise_std = -1;
  EXPECT_THROW(SensorEmulator(c, 1), std::invalid_argument);
  SensorEmulator e(SensorConfig{}, 1);
  scv::hil::SensorChannelConfig bad;
  bad.dropout_probability = 1.5;
  EXPECT_THROW(e.setChannelConfig(2, bad), std::invalid_argument);
  EXPECT_THROW(e.setChannelConfig(4, {}), std::out_of_range);
}

TEST(SensorEmulator, RunTimeReconfigurationTakesEffect) {
  SensorEmulator e(SensorConfig{}, 1);
  scv::hil::SensorChannelConfig biased;
  biased.bias = 0.5;
  e.setChannelConfig(0, biased);
  EXPECT_EQ(e.sample(0, Vec4(1, 0, 0, 0)).value[0], 1.5);
}
