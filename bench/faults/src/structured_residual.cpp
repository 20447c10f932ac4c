#include "scv/faults/structured_residual.hpp"

#include <cmath>
#include <cstdio>

namespace scv::faults {
namespace {
std::string fmt(double v, const char* f = "%g") {
  char b[32];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
const char* unitOf(int channel) {
  static const char* units[] = {"m", "m/s", "rad", "rad/s"};
  return units[channel];
}
}  // namespace

StructuredResidual::StructuredResidual(const scv::model::VehicleParams& vehicle, double T, int d,
                                       ResidualMonitorConfig config)
    : cfg_(config), d_(d), nominal_(vehicle, T, d), monitor_(config) {}

bool StructuredResidual::withinThreshold(const Vec4& r) const {
  for (int c = 0; c < 4; ++c)
    if (!(std::abs(r[c]) <= cfg_.threshold[c])) return false;  // NaN counts as over
  return true;
}

std::optional<Detection> StructuredResidual::reject() {
  candidate_.reset();
  ++counts_.rejected;
  std::optional<Detection> d;
  d.swap(withheld_);
  return d;
}

Detection StructuredResidual::confirm(double t, long step, const Vec4& x) {
  Candidate& c = *candidate_;
  const int j = c.channel;
  const double estimate = c.sum_e / (c.within + 1);  // the mean departure: less noisy than the onset alone
  offset_ = c.base;
  offset_[j] += estimate;
  // back within threshold of the nominal reading: the sensor is healthy again
  const bool healthy = std::abs(offset_[j]) <= cfg_.threshold[static_cast<std::size_t>(j)];
  if (healthy) offset_[j] = 0.0;
  const std::string& ch = sensorChannels()[static_cast<std::size_t>(j)];
  Detection d{t, DetectionSignal::kSensorResidual, ch,
              "mpc: sensor step on " + ch + " (" + fmt(estimate, "%+g") + " " + unitOf(j) + ", " +
                  fmt(std::abs(estimate) / cfg_.threshold[static_cast<std::size_t>(j)]) + "x threshold)" +
                  (healthy ? ": back to nominal" : ": readings compensated in the model residual")};
  nominal_ = std::move(c.prediction);
  if (auto p = nominal_.anyPredictionFor(step)) last_residual_ = (x - offset_) - *p;
  candidate_.reset();
  withheld_.reset();  // the model residual seen meanwhile was the step's propagation
  monitor_.reset();
  ++counts_.confirmed;
  return d;
}

std::optional<Detection> StructuredResidual::check(double t, long step, const Vec4& x) {
  std::optional<Detection> out;
  last_residual_.reset();
  if (candidate_) {
    Candidate& c = *candidate_;
    const auto j = static_cast<std::size_t>(c.channel);
    const auto any = c.prediction.anyPredictionFor(step);
    // Undecided for longer than the step's propagation through the delay takes, or the dedicated
    // prediction lost its history (a step without an accepted estimate): not the onset seen.
    if (!any || step - c.onset_step > 2L * cfg_.persist_samples + d_) {
      out = reject();
    } else {
      c.excluded = (*any)[c.channel];
      if (auto pc = c.prediction.predictionFor(step)) {
        const Vec4 r = (x - c.base) - *pc;
        bool fits = std::abs(r[c.channel]) > cfg_.threshold[j] && std::abs(r[c.channel] - c.step) <= cfg_.threshold[j];
        for (int i = 0; i < 4; ++i)
          if (i != c.channel && !(std::abs(r[i]) <= cfg_.threshold[static_cast<std::size_t>(i)])) fits = false;
        if (!fits) {
          out = reject();
        } else {
          c.sum_e += r[c.channel];
          if (++c.within >= cfg_.persist_samples - 1) return confirm(t, step, x);
        }
      }
    }
  }
  const auto p = nominal_.predictionFor(step);
  if (!p) return out;
  const Vec4 xc = x - offset_;
  const Vec4 r = xc - *p;
  last_residual_ = r;
  const bool was_quiet = monitor_.quiet();
  if (auto d = monitor_.update(t, toArray(xc), toArray(*p))) {
    if (candidate_) {
      withheld_ = d;  // explained by the open hypothesis if it is confirmed
    } else if (!out) {
      out = d;
    }
  }
  if (candidate_ || !was_quiet) return out;
  // the onset of an exceedance: a sensor step if it is on one channel alone
  int over = -1;
  for (int c = 0; c < 4; ++c) {
    if (std::abs(r[c]) <= cfg_.threshold[static_cast<std::size_t>(c)]) continue;
    if (over >= 0 || !std::isfinite(r[c])) return out;
    over = c;
  }
  if (over < 0) return out;
  candidate_ = Candidate{over, r[over], offset_, nominal_, (*p)[over], step, 0, r[over]};
  ++counts_.opened;
  // persist_samples 1: the onset alone decides, as it does for the monitor
  if (cfg_.persist_samples <= 1) return confirm(t, step, x);
  return out;
}

void StructuredResidual::record(long step, const Vec4& x, const Vec2& u) {
  nominal_.record(step, x - offset_, u);
  if (candidate_) {
    Vec4 xe = x - candidate_->base;
    xe[candidate_->channel] = candidate_->excluded;  // channel j from the prediction, not the reading
    candidate_->prediction.record(step, xe, u);
  }
}

}  // namespace scv::faults
