#include "scv/faults/detectors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace scv::faults {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTimeEps = 1e-9;
std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}
}  // namespace

const char* toString(EstimateState s) {
  switch (s) {
    case EstimateState::kNoData:
      return "no_data";
    case EstimateState::kValid:
      return "valid";
    case EstimateState::kHolding:
      return "holding";
    case EstimateState::kStale:
      return "stale";
  }
  return "?";
}

// ------------------------------------------------------------------ SampleValidator
SampleValidator::SampleValidator(SampleValidatorConfig config) : cfg_(config) {
  for (int c = 0; c < 4; ++c)
    if (!(cfg_.min[c] <= cfg_.max[c]))
      throw std::invalid_argument("sample validator: min > max for channel " + sensorChannels()[c]);
  if (!(cfg_.hold_max_s >= 0.0)) throw std::invalid_argument("sample validator: hold_max_s must be >= 0");
}

SampleVerdict SampleValidator::reject(double t_now, const std::string& reason, DetectionSignal sig,
                                      const std::string& subject) {
  ++rejected_;
  SampleVerdict v;
  v.reason = reason;
  const EstimateState before = state_;
  if (have_good_ && t_now - last_good_t_ <= cfg_.hold_max_s + kTimeEps) {
    state_ = EstimateState::kHolding;
    v.x = last_good_;
  } else {
    state_ = have_good_ ? EstimateState::kStale : EstimateState::kNoData;
    v.x.fill(kNaN);
  }
  v.state = state_;
  const std::string key = std::string(toString(sig)) + "/" + subject;
  if (sig != DetectionSignal::kSampleStale && reported_.insert(key).second) {
    v.detection = Detection{t_now, sig, subject,
                            "mpc: sample rejected (" + reason + ")" +
                                (state_ == EstimateState::kHolding ? ", last good estimate held" : "")};
  }
  if (state_ == EstimateState::kStale && before != EstimateState::kStale) {
    const std::string why = "mpc: estimate stale (no good sample for " + fmt(t_now - last_good_t_) + " s" +
                            (reason.empty() ? "" : "; " + reason) + ")";
    // A stale transition outranks the rejection detection of the same call; the rejection is then
    // reported with the next rejected sample.
    if (v.detection) reported_.erase(key);
    v.detection = Detection{t_now, DetectionSignal::kSampleStale, subject, why};
  }
  return v;
}

SampleVerdict SampleValidator::onSample(double t_now, double sample_t, const std::array<double, 4>& value,
                                        const std::array<bool, 4>& valid) {
  // Frozen-channel bookkeeping runs on every sample so that the count is of consecutive samples.
  std::string frozen;
  if (cfg_.frozen_samples > 0) {
    for (int c = 0; c < 4; ++c) {
      repeats_[c] = (have_prev_ && valid[c] && value[c] == prev_value_[c]) ? repeats_[c] + 1 : 1;
      prev_value_[c] = value[c];
      if (frozen.empty() && valid[c] && repeats_[c] >= cfg_.frozen_samples) frozen = sensorChannels()[c];
    }
    have_prev_ = true;
  }
  if (cfg_.max_age_s > 0.0 && t_now - sample_t > cfg_.max_age_s + kTimeEps)
    return reject(t_now, "late by " + fmt(t_now - sample_t) + " s", DetectionSignal::kSampleLate, "sensor");
  for (int c = 0; c < 4; ++c) {
    const std::string& ch = sensorChannels()[c];
    if (!valid[c]) return reject(t_now, "invalid " + ch, DetectionSignal::kSampleRejected, ch);
    if (std::isnan(value[c])) return reject(t_now, "nan on " + ch, DetectionSignal::kSampleRejected, ch);
    if (!(value[c] >= cfg_.min[c] && value[c] <= cfg_.max[c]))
      return reject(t_now, ch + "=" + fmt(value[c]) + " outside [" + fmt(cfg_.min[c]) + ", " + fmt(cfg_.max[c]) + "]",
                    DetectionSignal::kSampleRejected, ch);
  }
  if (!frozen.empty())
    return reject(t_now, frozen + " frozen for " + std::to_string(cfg_.frozen_samples) + " samples",
                  DetectionSignal::kSampleRejected, frozen);
  state_ = EstimateState::kValid;
  have_good_ = true;
  last_good_ = value;
  last_good_t_ = t_now;
  reported_.clear();
  SampleVerdict v;
  v.accepted = true;
  v.state = state_;
  v.x = value;
  return v;
}

SampleVerdict SampleValidator::onNoSample(double t_now) {
  SampleVerdict v;
  const EstimateState before = state_;
  if (!have_good_) {
    v.x.fill(kNaN);
    v.state = state_;
    return v;
  }
  if (t_now - last_good_t_ <= cfg_.hold_max_s + kTimeEps) {
    // Still within the hold time: keep using the last good estimate (one missed period is normal
    // jitter in real time; the state is kHolding so that the mpc can count it).
    if (state_ == EstimateState::kValid && t_now > last_good_t_ + kTimeEps) state_ = EstimateState::kHolding;
    v.x = last_good_;
  } else {
    state_ = EstimateState::kStale;
    v.x.fill(kNaN);
    if (before != EstimateState::kStale)
      v.detection = Detection{t_now, DetectionSignal::kSampleStale, "sensor",
                              "mpc: estimate stale (no sample for " + fmt(t_now - last_good_t_) + " s)"};
  }
  v.state = state_;
  return v;
}

// ------------------------------------------------------------------ CommandWatchdog
const char* toString(FailSafeMode m) { return m == FailSafeMode::kHold ? "hold" : "trim"; }
const char* toString(WatchdogState s) {
  switch (s) {
    case WatchdogState::kWaiting:
      return "waiting";
    case WatchdogState::kActive:
      return "active";
    case WatchdogState::kFailSafe:
      return "fail_safe";
  }
  return "?";
}

CommandWatchdog::CommandWatchdog(CommandWatchdogConfig config) : cfg_(config) {
  if (!(cfg_.period_s > 0.0) || !(cfg_.timeout_periods > 0.0))
    throw std::invalid_argument("command watchdog: period_s and timeout_periods must be > 0");
  last_u_ = cfg_.trim_rad;
}

void CommandWatchdog::onCommand(double t_now, double command_t, const std::array<double, 2>& u) {
  if (command_t <= newest_stamp_) return;                    // not newer than what we have: duplicate or reordered
  if (!std::isfinite(u[0]) || !std::isfinite(u[1])) return;  // never apply a non-finite command
  newest_stamp_ = command_t;
  last_u_ = u;
  last_rx_t_ = t_now;
  fresh_ = true;
}

WatchdogOutput CommandWatchdog::update(double t_now) {
  WatchdogOutput out;
  if (fresh_) {
    if (state_ == WatchdogState::kFailSafe) out.recovered = true;
    state_ = WatchdogState::kActive;
    fresh_ = false;
  } else if (state_ == WatchdogState::kActive && t_now - last_rx_t_ > cfg_.timeout_periods * cfg_.period_s + kTimeEps) {
    state_ = WatchdogState::kFailSafe;
    out.entered_fail_safe = true;
    ++entries_;
    out.detection = Detection{t_now, DetectionSignal::kCommandTimeout, "command",
                              std::string("gateway: fail-safe ") + toString(cfg_.mode) + " (no command for " +
                                  fmt(t_now - last_rx_t_) + " s)"};
  }
  out.state = state_;
  switch (state_) {
    case WatchdogState::kWaiting:
      out.u = cfg_.trim_rad;
      break;
    case WatchdogState::kActive:
      out.u = last_u_;
      break;
    case WatchdogState::kFailSafe:
      out.u = cfg_.mode == FailSafeMode::kHold ? last_u_ : cfg_.trim_rad;
      break;
  }
  return out;
}

// ------------------------------------------------------------------ SequenceMonitor
SequenceMonitor::SequenceMonitor(std::string topic, std::string reader, double report_interval_s)
    : topic_(std::move(topic)), reader_(std::move(reader)), interval_(report_interval_s) {}

std::optional<Detection> SequenceMonitor::report(double t, DetectionSignal s, const std::string& what) {
  const int i = s == DetectionSignal::kSequenceGap ? 0 : s == DetectionSignal::kDuplicate ? 1 : 2;
  if (t - last_report_[i] < interval_) return std::nullopt;
  last_report_[i] = t;
  return Detection{t, s, topic_, reader_ + ": " + what + " on " + topic_};
}

SequenceMonitor::Result SequenceMonitor::onSample(double t_now, uint64_t seq) {
  Result r;
  const bool seen = std::find(recent_.begin(), recent_.end(), seq) != recent_.end();
  if (seen) {
    ++duplicates_;
    r.deliver = false;
    r.detection = report(t_now, DetectionSignal::kDuplicate, "duplicate sample " + std::to_string(seq));
    return r;
  }
  recent_.push_back(seq);
  if (recent_.size() > 256) recent_.pop_front();
  if (!have_) {
    have_ = true;
    newest_ = seq;
    return r;
  }
  if (seq < newest_) {
    ++reordered_;
    if (lost_ > 0) --lost_;  // it was counted as lost when the gap appeared
    r.deliver = false;
    r.detection = report(t_now, DetectionSignal::kReordered, "out-of-order sample " + std::to_string(seq));
    return r;
  }
  if (seq > newest_ + 1) {
    lost_ += seq - newest_ - 1;
    r.detection = report(t_now, DetectionSignal::kSequenceGap,
                         std::to_string(seq - newest_ - 1) + " sample(s) missing before " + std::to_string(seq));
  }
  newest_ = seq;
  return r;
}

// ------------------------------------------------------------------ ActuatorTrackingMonitor
ActuatorTrackingMonitor::ActuatorTrackingMonitor(ActuatorTrackingConfig config) : cfg_(config) {}

std::vector<Detection> ActuatorTrackingMonitor::update(double t, const std::array<double, 2>& expected,
                                                       const std::array<double, 2>& applied) {
  std::vector<Detection> d;
  for (int c = 0; c < 2; ++c) {
    const double err = std::abs(expected[c] - applied[c]);
    if (!(err <= cfg_.tolerance_rad)) {  // NaN counts as not tracking
      if (!since_[c]) since_[c] = t;
      if (!reported_[c] && t - *since_[c] >= cfg_.persist_s - kTimeEps) {
        reported_[c] = true;
        const std::string& ch = actuatorChannels()[c];
        d.push_back(Detection{t, DetectionSignal::kActuatorTracking, ch,
                              "gateway: " + ch + " not following its command (error " + fmt(err) + " rad)"});
      }
    } else {
      since_[c].reset();
      reported_[c] = false;
    }
  }
  return d;
}

// ------------------------------------------------------------------ DeadlineMonitor
DeadlineMonitor::DeadlineMonitor(std::string topic, std::string reader)
    : topic_(std::move(topic)), reader_(std::move(reader)) {}

DeadlineMonitor::Result DeadlineMonitor::update(double t, uint64_t missed_total, uint64_t received_total) {
  Result r;
  const bool new_miss = missed_total > missed_;
  const bool new_sample = received_total > received_;
  missed_ = missed_total;
  received_ = received_total;
  if (new_miss && !missing_) {
    missing_ = true;
    r.detection = Detection{t, DetectionSignal::kDeadlineMissed, topic_,
                            reader_ + ": no sample on " + topic_ + " within its DDS deadline"};
  } else if (missing_ && !new_miss && new_sample) {
    missing_ = false;
    r.recovered = true;
  }
  return r;
}

// ------------------------------------------------------------------ WriterLivelinessMonitor
WriterLivelinessMonitor::WriterLivelinessMonitor(std::string topic, std::string writer_service, std::string reader)
    : topic_(std::move(topic)), writer_(std::move(writer_service)), reader_(std::move(reader)) {}

WriterLivelinessMonitor::Result WriterLivelinessMonitor::update(double t, uint64_t lost_total, uint64_t alive_total) {
  Result r;
  const bool new_loss = lost_total > lost_total_;
  const bool new_alive = alive_total > alive_total_;
  lost_total_ = lost_total;
  alive_total_ = alive_total;
  if (new_loss) {  // every loss is reported (a restarted writer can be lost again)
    lost_ = true;
    r.detection = Detection{t, DetectionSignal::kLivelinessLost, writer_,
                            reader_ + ": the writer of " + topic_ + " (" + writer_ + ") lost its DDS liveliness"};
  } else if (lost_ && new_alive) {
    lost_ = false;
    r.recovered = true;
  }
  return r;
}

// ------------------------------------------------------------------ CanTransmitMonitor
std::optional<Detection> CanTransmitMonitor::update(double t, bool frame_failed, const std::string& reaction) {
  if (!frame_failed) {
    failing_ = false;
    return std::nullopt;
  }
  ++failed_;
  if (failing_) return std::nullopt;
  failing_ = true;
  return Detection{t, DetectionSignal::kCanTxError, "can", reaction};
}

// ------------------------------------------------------------------ ResidualMonitor
ResidualMonitor::ResidualMonitor(ResidualMonitorConfig config) : cfg_(config) {}

std::optional<Detection> ResidualMonitor::update(double t, const std::array<double, 4>& measured,
                                                 const std::array<double, 4>& predicted) {
  int worst = -1;
  double worst_ratio = 1.0;
  for (int c = 0; c < 4; ++c) {
    const double ratio = std::abs(measured[c] - predicted[c]) / cfg_.threshold[c];
    if (!(ratio <= worst_ratio)) {
      worst_ratio = std::isnan(ratio) ? std::numeric_limits<double>::infinity() : ratio;
      worst = c;
    }
  }
  if (worst < 0) {
    over_ = 0;
    if (in_episode_ && ++under_ >= cfg_.persist_samples) in_episode_ = false;
    return std::nullopt;
  }
  under_ = 0;
  if (in_episode_ || ++over_ < cfg_.persist_samples) return std::nullopt;
  in_episode_ = true;
  over_ = 0;
  const std::string& ch = sensorChannels()[worst];
  return Detection{t, DetectionSignal::kModelResidual, ch,
                   "mpc: model residual on " + ch + " (" + fmt(worst_ratio) + "x threshold)"};
}

}  // namespace scv::faults
