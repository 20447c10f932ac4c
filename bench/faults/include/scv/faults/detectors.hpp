#pragma once
// Plain state machines that notice faults and react: the mpc's SampleValidator, the gateway's
// CommandWatchdog, and monitors for sequence numbers, actuator tracking and model residuals.
// All take bench time as an argument (no clock of their own), so they are exact in lockstep and
// testable with a fake clock. Each returns a Detection (for the ledger, published as a bench
// event) on the transitions worth reporting, not on every sample.
#include <array>
#include <cstdint>
#include <deque>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "scv/faults/ledger.hpp"

namespace scv::faults {

// ------------------------------------------------------------------ mpc: sample validation
struct SampleValidatorConfig {
  // Accepted range per channel z, w, theta, q (m, m/s, rad, rad/s), inclusive. These are sanity
  // bounds that catch garbage, not flight limits: the paper's controllers run without actuator
  // limits and a 1 m step with lmi-fcv reaches w = 51.5 m/s and q = -35 rad/s in its first ticks,
  // which must not be mistaken for a sensor fault. |theta| beyond pi/2 has no meaning in the
  // pitch-plane model.
  std::array<double, 4> min{-100.0, -200.0, -1.5707963267948966, -200.0};
  std::array<double, 4> max{100.0, 200.0, 1.5707963267948966, 200.0};
  double hold_max_s = 0.04;  // the last good estimate is used at most this long after it arrived
  double max_age_s = 0.0;    // > 0: a sample whose time stamp is older than this on arrival is rejected
  int frozen_samples = 0;    // > 0: a channel repeating exactly the same value this many samples in a row is rejected
};

enum class EstimateState { kNoData, kValid, kHolding, kStale };
const char* toString(EstimateState s);

struct SampleVerdict {
  bool accepted = false;  // this sample is the estimate
  EstimateState state = EstimateState::kNoData;
  std::array<double, 4> x{};  // the estimate to use: the sample, the held last good one, or NaN (stale/no data)
  std::string reason;         // why the sample was rejected ("nan on z", ...); empty if accepted
  std::optional<Detection> detection;
  bool usable() const { return state == EstimateState::kValid || state == EstimateState::kHolding; }
};

// Accept -> kValid. Reject -> kHolding while the last good estimate is at most hold_max_s old,
// then kStale (x NaN: the controller must not compute with it). The first good sample after that
// recovers to kValid. A detection is returned for each new (reason, channel) within a rejection
// episode and on becoming stale; an episode ends with the next accepted sample.
class SampleValidator {
 public:
  explicit SampleValidator(SampleValidatorConfig config = {});
  // A sample arrived at bench time t_now; sample_t is its time stamp.
  SampleVerdict onSample(double t_now, double sample_t, const std::array<double, 4>& value,
                         const std::array<bool, 4>& valid);
  // A control period passed without a sample.
  SampleVerdict onNoSample(double t_now);
  EstimateState state() const { return state_; }
  uint64_t rejected() const { return rejected_; }
  const SampleValidatorConfig& config() const { return cfg_; }

 private:
  SampleVerdict reject(double t_now, const std::string& reason, DetectionSignal sig, const std::string& subject);
  SampleValidatorConfig cfg_;
  EstimateState state_ = EstimateState::kNoData;
  std::array<double, 4> last_good_{};
  double last_good_t_ = 0.0;
  bool have_good_ = false;
  std::set<std::string> reported_;  // "<signal>/<subject>" reported in this episode
  std::array<double, 4> prev_value_{};
  std::array<int, 4> repeats_{};
  bool have_prev_ = false;
  uint64_t rejected_ = 0;
};

// ------------------------------------------------------------------ gateway: command watchdog
enum class FailSafeMode { kHold, kTrim };
const char* toString(FailSafeMode m);  // "hold", "trim"

struct CommandWatchdogConfig {
  double period_s = 0.008;       // control period
  double timeout_periods = 2.0;  // commands missing for more than this many periods -> fail-safe
  FailSafeMode mode = FailSafeMode::kHold;
  std::array<double, 2> trim_rad{0.099326, -0.032135};  // [delta_f, delta_c]; u* of docs/model-notes.md
};

enum class WatchdogState { kWaiting, kActive, kFailSafe };
const char* toString(WatchdogState s);

struct WatchdogOutput {
  WatchdogState state = WatchdogState::kWaiting;
  std::array<double, 2> u{};       // deflections to apply now
  bool entered_fail_safe = false;  // this update
  bool recovered = false;          // this update: commands returned after a fail-safe
  std::optional<Detection> detection;
};

// kWaiting (no command yet: trim) -> kActive on the first command. kActive -> kFailSafe when no
// command has arrived for more than timeout_periods * period_s (hold: the last command; trim: the
// configured trim). kFailSafe -> kActive on the next command (recovery).
class CommandWatchdog {
 public:
  explicit CommandWatchdog(CommandWatchdogConfig config = {});
  // A command arrived at bench time t_now; command_t is its time stamp. A command stamped older
  // than the newest one seen is ignored (duplicate or reordered sample).
  void onCommand(double t_now, double command_t, const std::array<double, 2>& u);
  // Call every gateway period (and whenever a command arrived) before applying u.
  WatchdogOutput update(double t_now);
  WatchdogState state() const { return state_; }
  uint64_t failSafeEntries() const { return entries_; }

 private:
  CommandWatchdogConfig cfg_;
  WatchdogState state_ = WatchdogState::kWaiting;
  std::array<double, 2> last_u_{};
  double last_rx_t_ = 0.0;
  double newest_stamp_ = -1e300;
  bool fresh_ = false;  // a command arrived since the last update
  uint64_t entries_ = 0;
};

// ------------------------------------------------------------------ sequence numbers
// Per reader and topic: gaps (lost samples), duplicates and out-of-order samples from the
// SampleHeader.seq. Detections are rate-limited to one per signal per report_interval_s.
class SequenceMonitor {
 public:
  SequenceMonitor(std::string topic, std::string reader, double report_interval_s = 1.0);
  struct Result {
    bool deliver = true;  // false for duplicates and for samples older than the newest (drop them)
    std::optional<Detection> detection;
  };
  Result onSample(double t_now, uint64_t seq);
  uint64_t lost() const { return lost_; }
  uint64_t duplicates() const { return duplicates_; }
  uint64_t reordered() const { return reordered_; }

 private:
  std::optional<Detection> report(double t, DetectionSignal s, const std::string& what);
  std::string topic_, reader_;
  double interval_;
  bool have_ = false;
  uint64_t newest_ = 0;
  std::deque<uint64_t> recent_;  // the last 256 sequence numbers seen
  std::array<double, 3> last_report_{-1e300, -1e300, -1e300};
  uint64_t lost_ = 0, duplicates_ = 0, reordered_ = 0;
};

// ------------------------------------------------------------------ actuator tracking
struct ActuatorTrackingConfig {
  double tolerance_rad = 0.01;  // |expected - applied| above this ...
  double persist_s = 0.05;      // ... for longer than this -> detection
};
// expected: where a healthy actuator would be (the command clamped to the nominal travel, after
// its nominal lag if the caller models one). One detection per channel per episode.
class ActuatorTrackingMonitor {
 public:
  explicit ActuatorTrackingMonitor(ActuatorTrackingConfig config = {});
  std::vector<Detection> update(double t, const std::array<double, 2>& expected, const std::array<double, 2>& applied);

 private:
  ActuatorTrackingConfig cfg_;
  std::array<std::optional<double>, 2> since_{};
  std::array<bool, 2> reported_{};
};

// ------------------------------------------------------------------ DDS deadline of an input
// The reader's DDS DEADLINE listener counts missed deadlines (a period of the XML profile without
// a sample); the service polls the totals once per period. One detection when a run of misses
// begins; `recovered` when samples arrive again in a period without a new miss.
class DeadlineMonitor {
 public:
  DeadlineMonitor(std::string topic, std::string reader);
  struct Result {
    std::optional<Detection> detection;
    bool recovered = false;
  };
  Result update(double t, uint64_t missed_total, uint64_t received_total);
  bool missing() const { return missing_; }
  const std::string& topic() const { return topic_; }

 private:
  std::string topic_, reader_;
  bool missing_ = false;
  uint64_t missed_ = 0, received_ = 0;
};

// ------------------------------------------------------------------ writer liveliness
// DDS LIVELINESS of the writer of one data input (real time): the reader's listener counts the
// writers that lost their liveliness (lease expired: the process was killed or stopped) and those
// that became alive (the first match, a restarted writer). One liveliness_lost detection per loss,
// subject the writing service (the ledger relates it to process faults of that service and
// downstream); `recovered` when a writer is alive again after a loss.
class WriterLivelinessMonitor {
 public:
  WriterLivelinessMonitor(std::string topic, std::string writer_service, std::string reader);
  struct Result {
    std::optional<Detection> detection;
    bool recovered = false;
  };
  Result update(double t, uint64_t lost_total, uint64_t alive_total);
  bool lost() const { return lost_; }

 private:
  std::string topic_, writer_, reader_;
  bool lost_ = false;
  uint64_t lost_total_ = 0, alive_total_ = 0;
};

// ------------------------------------------------------------------ CAN transmit errors
// One detection when a run of failed CAN transmissions begins (subject "can"); the run ends with
// the next frame sent.
class CanTransmitMonitor {
 public:
  std::optional<Detection> update(double t, bool frame_failed, const std::string& reaction);
  uint64_t failed() const { return failed_; }

 private:
  bool failing_ = false;
  uint64_t failed_ = 0;
};

// ------------------------------------------------------------------ model residual
struct ResidualMonitorConfig {
  // |measured - predicted| per channel z, w, theta, q (m, m/s, rad, rad/s). Chosen between the
  // fault-free envelope of step.yaml (baseline: 1e-4 m, 0.021 m/s, 1.1e-4 rad, 0.032 rad/s, from
  // its wall contacts; noise-free sensors) and the smallest default fault, plant.force_pulse
  // (200 N: 3e-4 m, 0.074 m/s per 8 ms step); tests/faults/test_residual_prediction.cpp measures both.
  std::array<double, 4> threshold{0.002, 0.04, 0.002, 0.1};
  int persist_samples = 3;  // consecutive samples over threshold
};
// measured vs the model's one-step prediction (computed by the mpc from its discrete model).
// One detection per episode (ends after persist_samples consecutive samples within threshold).
class ResidualMonitor {
 public:
  explicit ResidualMonitor(ResidualMonitorConfig config = {});
  std::optional<Detection> update(double t, const std::array<double, 4>& measured,
                                  const std::array<double, 4>& predicted);
  // No sample over threshold counted and no episode open: the next exceedance is an onset.
  bool quiet() const { return over_ == 0 && !in_episode_; }
  // Forgets the counts and the episode (the residual it is fed has been replaced).
  void reset() {
    over_ = under_ = 0;
    in_episode_ = false;
  }

 private:
  ResidualMonitorConfig cfg_;
  int over_ = 0, under_ = 0;
  bool in_episode_ = false;
};

}  // namespace scv::faults
