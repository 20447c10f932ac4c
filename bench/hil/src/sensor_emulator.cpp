#include "scv/hil/sensor_emulator.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace scv::hil {
namespace {

// splitmix64 (Steele, Lea, Flood 2014): decorrelates the per-channel seeds derived from one seed.
uint64_t splitmix64(uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from the top 53 bits (exactly representable).
double uniform01(std::mt19937_64& g) { return static_cast<double>(g() >> 11) * 0x1.0p-53; }

void checkChannel(int channel, const SensorChannelConfig& c) {
  if (channel < 0 || channel > 3) throw std::out_of_range("sensor channel out of range");
  const char* n = kSensorChannelNames[channel];
  if (!(c.noise_std >= 0.0) || !std::isfinite(c.noise_std))
    throw std::invalid_argument(std::string("sensor ") + n + ": noise_std must be finite and >= 0");
  if (!std::isfinite(c.bias)) throw std::invalid_argument(std::string("sensor ") + n + ": bias must be finite");
  if (!(c.quantum >= 0.0) || !std::isfinite(c.quantum))
    throw std::invalid_argument(std::string("sensor ") + n + ": quantum must be finite and >= 0");
  if (!(c.dropout_probability >= 0.0 && c.dropout_probability <= 1.0))
    throw std::invalid_argument(std::string("sensor ") + n + ": dropout_probability must be in [0, 1]");
}

}  // namespace

SensorEmulator::SensorEmulator(SensorConfig config, uint64_t seed) : config_(config) {
  for (int i = 0; i < 4; ++i) {
    checkChannel(i, config_.channel[i]);
    rng_[i].seed(splitmix64(seed ^ splitmix64(static_cast<uint64_t>(i) + 1)));
  }
}

void SensorEmulator::setChannelConfig(int channel, const SensorChannelConfig& cfg) {
  checkChannel(channel, cfg);
  config_.channel[channel] = cfg;
}

// Marsaglia polar method. The rejection loop draws a variable number of uniforms; the second deviate
// of each pair is discarded so that each sample consumes whole pairs independently of history.
double SensorEmulator::normal(int channel) {
  auto& g = rng_[channel];
  for (;;) {
    const double u = 2.0 * uniform01(g) - 1.0;
    const double v = 2.0 * uniform01(g) - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) return u * std::sqrt(-2.0 * std::log(s) / s);
  }
}

SensorReading SensorEmulator::sample(double t, const Vec4& truth) {
  SensorReading r;
  r.t = t;
  for (int i = 0; i < 4; ++i) {
    const SensorChannelConfig& c = config_.channel[i];
    // Draw the same random numbers whatever the outcome (see header).
    const double dropout_draw = uniform01(rng_[i]);
    const double n = normal(i);
    const bool ok = c.enabled && std::isfinite(truth[i]) && !(dropout_draw < c.dropout_probability);
    if (!ok) {
      r.value[i] = std::numeric_limits<double>::quiet_NaN();
      r.valid[i] = false;
      continue;
    }
    double v = truth[i] + c.bias + c.noise_std * n;
    if (c.quantum > 0.0) v = c.quantum * std::round(v / c.quantum);
    r.value[i] = v;
    r.valid[i] = true;
  }
  return r;
}

Vec4 stateFromReading(const SensorReading& r) {
  Vec4 x;
  for (int i = 0; i < 4; ++i) x[i] = r.valid[i] ? r.value[i] : std::numeric_limits<double>::quiet_NaN();
  return x;
}

}  // namespace scv::hil
