#pragma once
// Sensor emulation: per channel (z, w, theta, q) the reading is
//   value = quantise(truth + bias + noise),  noise ~ N(0, noise_std^2),
//   quantise(v) = quantum * round(v / quantum)   (quantum = 0: no quantisation).
// Noise comes from one std::mt19937_64 stream per channel, seeded from (seed, channel) with
// splitmix64, and the normal deviates are made here (Marsaglia polar method) rather than by
// std::normal_distribution, whose algorithm is implementation-defined: the same seed gives the same
// numbers with any standard library. A channel is invalid (valid = false, value = NaN) when it is
// disabled, when it drops out (probability dropout_probability per sample), or when the truth is
// not finite. Every sample draws the same number of random numbers whatever the outcome, so
// changing one channel's config never shifts another channel's noise sequence.
#include <array>
#include <cstdint>
#include <random>

#include "scv/hil/types.hpp"

namespace scv::hil {

struct SensorChannelConfig {
  bool enabled = true;
  double noise_std = 0.0;            // standard deviation, channel unit (m, m/s, rad, rad/s)
  double bias = 0.0;                 // constant offset, channel unit
  double quantum = 0.0;              // quantisation step, channel unit; 0 = none
  double dropout_probability = 0.0;  // per sample, in [0, 1]
};

struct SensorConfig {
  std::array<SensorChannelConfig, 4> channel;  // indexed by SensorChannel
};

struct SensorReading {
  double t = 0.0;                 // bench time of the sample, s
  std::array<double, 4> value{};  // z, w, theta, q (NaN where !valid)
  std::array<bool, 4> valid{};
};

class SensorEmulator {
 public:
  SensorEmulator(SensorConfig config, uint64_t seed);
  SensorReading sample(double t, const Vec4& truth);
  // Run-time reconfiguration (fault injection: noise burst, bias drift, dead channel).
  void setChannelConfig(int channel, const SensorChannelConfig& cfg);
  const SensorConfig& config() const { return config_; }

 private:
  double normal(int channel);
  SensorConfig config_;
  std::array<std::mt19937_64, 4> rng_;
};

// The state estimate the controller gets from a reading: the values, NaN for invalid channels
// (the controller rejects such a state and holds its last command).
Vec4 stateFromReading(const SensorReading& r);

}  // namespace scv::hil
