#include <gtest/gtest.h>

#include <cmath>

#include "scv/faults/detectors.hpp"

using namespace scv::faults;

namespace {
constexpr double kT = 0.008;
const std::array<bool, 4> kAllValid{true, true, true, true};
const std::array<double, 4> kGood{1.0, 0.1, 0.01, 0.2};
}  // namespace

TEST(SampleValidator, AcceptsGoodSamplesAndRejectsNanInvalidAndOutOfRange) {
  SampleValidatorConfig cfg;
  cfg.min = {-10, -5, -0.5, -5};
  cfg.max = {10, 5, 0.5, 5};
  SampleValidator v(cfg);
  auto r = v.onSample(0.0, 0.0, kGood, kAllValid);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.state, EstimateState::kValid);
  EXPECT_EQ(r.x, kGood);

  auto bad = kGood;
  bad[2] = std::nan("");
  r = v.onSample(kT, kT, bad, kAllValid);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.state, EstimateState::kHolding);
  EXPECT_EQ(r.x, kGood);  // last good estimate held
  EXPECT_EQ(r.reason, "nan on theta");
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kSampleRejected);
  EXPECT_EQ(r.detection->subject, "theta");
  EXPECT_NE(r.detection->reaction.find("mpc: sample rejected (nan on theta), last good estimate held"),
            std::string::npos);
  // the same problem again: rejected but not reported again within the episode
  r = v.onSample(2 * kT, 2 * kT, bad, kAllValid);
  EXPECT_FALSE(r.accepted);
  EXPECT_FALSE(r.detection);
  // a different problem in the same episode is reported
  bad = kGood;
  bad[0] = 11.0;
  r = v.onSample(3 * kT, 3 * kT, bad, kAllValid);
  EXPECT_EQ(r.reason, "z=11 outside [-10, 10]");
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->subject, "z");
  auto invalid = kAllValid;
  invalid[1] = false;
  r = v.onSample(4 * kT, 4 * kT, kGood, invalid);
  EXPECT_EQ(r.reason, "invalid w");
  EXPECT_EQ(v.rejected(), 4u);
}

TEST(SampleValidator, HoldsForABoundedTimeThenDeclaresStaleAndRecovers) {
  SampleValidatorConfig cfg;
  cfg.hold_max_s = 0.024;  // three periods
  SampleValidator v(cfg);
  v.onSample(0.0, 0.0, kGood, kAllValid);
  auto bad = kGood;
  bad[0] = std::nan("");
  std::vector<EstimateState> states;
  std::optional<Detection> stale;
  for (int k = 1; k <= 5; ++k) {
    auto r = v.onSample(k * kT, k * kT, bad, kAllValid);
    states.push_back(r.state);
    if (r.state == EstimateState::kStale) {
      EXPECT_TRUE(std::isnan(r.x[0]) && std::isnan(r.x[3]));  // nothing to compute with
      EXPECT_FALSE(r.usable());
      if (r.detection) stale = r.detection;
    }
  }
  EXPECT_EQ(states,
            (std::vector<EstimateState>{EstimateState::kHolding, EstimateState::kHolding, EstimateState::kHolding,
                                        EstimateState::kStale, EstimateState::kStale}));
  ASSERT_TRUE(stale);
  EXPECT_EQ(stale->signal, DetectionSignal::kSampleStale);
  EXPECT_DOUBLE_EQ(stale->t_s, 4 * kT);
  auto r = v.onSample(6 * kT, 6 * kT, kGood, kAllValid);
  EXPECT_TRUE(r.accepted);
  EXPECT_EQ(r.state, EstimateState::kValid);
}

TEST(SampleValidator, MissingSamplesHoldThenGoStale) {
  SampleValidatorConfig cfg;
  cfg.hold_max_s = 0.016;
  SampleValidator v(cfg);
  EXPECT_EQ(v.onNoSample(0.0).state, EstimateState::kNoData);
  v.onSample(0.0, 0.0, kGood, kAllValid);
  auto r = v.onNoSample(kT);
  EXPECT_EQ(r.state, EstimateState::kHolding);
  EXPECT_EQ(r.x, kGood);
  EXPECT_FALSE(r.detection);
  EXPECT_EQ(v.onNoSample(2 * kT).state, EstimateState::kHolding);
  r = v.onNoSample(3 * kT);
  EXPECT_EQ(r.state, EstimateState::kStale);
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->subject, "sensor");
  EXPECT_FALSE(v.onNoSample(4 * kT).detection);  // reported once
}

TEST(SampleValidator, LateAndFrozenSamplesAreRejectedWhenConfigured) {
  SampleValidatorConfig cfg;
  cfg.max_age_s = 0.012;
  cfg.frozen_samples = 3;
  SampleValidator v(cfg);
  EXPECT_TRUE(v.onSample(0.0, 0.0, kGood, kAllValid).accepted);
  auto r = v.onSample(0.040, 0.024, {1.1, 0.1, 0.01, 0.21}, kAllValid);  // 16 ms old
  EXPECT_FALSE(r.accepted);
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kSampleLate);
  // theta repeats exactly: 2nd repeat is fine, 3rd in a row is frozen
  EXPECT_TRUE(v.onSample(0.048, 0.048, {1.2, 0.2, 0.5, 0.3}, kAllValid).accepted);
  EXPECT_TRUE(v.onSample(0.056, 0.056, {1.3, 0.3, 0.5, 0.4}, kAllValid).accepted);
  r = v.onSample(0.064, 0.064, {1.4, 0.4, 0.5, 0.5}, kAllValid);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "theta frozen for 3 samples");
}

TEST(CommandWatchdog, FailSafeHoldAfterTwoMissedPeriodsAndRecovery) {
  CommandWatchdogConfig cfg;
  cfg.period_s = kT;
  cfg.mode = FailSafeMode::kHold;
  CommandWatchdog w(cfg);
  auto out = w.update(0.0);
  EXPECT_EQ(out.state, WatchdogState::kWaiting);
  EXPECT_EQ(out.u, cfg.trim_rad);
  // commands every period up to t = 10 T, then silence
  for (int k = 0; k <= 10; ++k) {
    w.onCommand(k * kT, k * kT, {0.1 + k * 0.001, -0.03});
    out = w.update(k * kT);
    EXPECT_EQ(out.state, WatchdogState::kActive);
  }
  EXPECT_EQ(w.update(11 * kT).state, WatchdogState::kActive);  // one missing command: jitter
  EXPECT_EQ(w.update(12 * kT).state, WatchdogState::kActive);  // exactly two periods: not yet
  out = w.update(13 * kT);                                     // within two periods after the deadline (11 T)
  EXPECT_EQ(out.state, WatchdogState::kFailSafe);
  EXPECT_TRUE(out.entered_fail_safe);
  EXPECT_DOUBLE_EQ(out.u[0], 0.11);  // hold: the last command
  ASSERT_TRUE(out.detection);
  EXPECT_EQ(out.detection->signal, DetectionSignal::kCommandTimeout);
  EXPECT_NE(out.detection->reaction.find("gateway: fail-safe hold"), std::string::npos);
  out = w.update(14 * kT);
  EXPECT_FALSE(out.entered_fail_safe);
  EXPECT_FALSE(out.detection);
  // commands return
  w.onCommand(20 * kT, 20 * kT, {0.09, -0.031});
  out = w.update(20 * kT);
  EXPECT_EQ(out.state, WatchdogState::kActive);
  EXPECT_TRUE(out.recovered);
  EXPECT_DOUBLE_EQ(out.u[0], 0.09);
  EXPECT_EQ(w.failSafeEntries(), 1u);
}

TEST(CommandWatchdog, TrimModeAppliesTheTrimAndStaleOrDuplicateCommandsAreIgnored) {
  CommandWatchdogConfig cfg;
  cfg.period_s = kT;
  cfg.mode = FailSafeMode::kTrim;
  cfg.trim_rad = {0.099326, -0.032135};
  CommandWatchdog w(cfg);
  w.onCommand(0.0, 0.0, {0.2, 0.0});
  w.update(0.0);
  auto out = w.update(3 * kT);
  EXPECT_EQ(out.state, WatchdogState::kFailSafe);
  EXPECT_EQ(out.u, cfg.trim_rad);
  w.onCommand(4 * kT, 0.0, {0.3, 0.0});  // a re-delivered old command does not recover
  EXPECT_EQ(w.update(4 * kT).state, WatchdogState::kFailSafe);
  w.onCommand(5 * kT, 5 * kT, {std::nan(""), 0.0});  // never apply a NaN command
  EXPECT_EQ(w.update(5 * kT).state, WatchdogState::kFailSafe);
}

TEST(SequenceMonitor, DetectsGapsDuplicatesAndReorderingRateLimited) {
  SequenceMonitor m("sensor", "mpc", 1.0);
  EXPECT_TRUE(m.onSample(0.0, 0).deliver);
  EXPECT_FALSE(m.onSample(0.0, 1).detection);
  auto r = m.onSample(0.01, 4);  // 2 and 3 missing
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kSequenceGap);
  EXPECT_EQ(r.detection->subject, "sensor");
  EXPECT_EQ(r.detection->reaction, "mpc: 2 sample(s) missing before 4 on sensor");
  EXPECT_EQ(m.lost(), 2u);
  r = m.onSample(0.02, 3);  // late arrival of 3
  EXPECT_FALSE(r.deliver);
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kReordered);
  EXPECT_EQ(m.lost(), 1u);
  r = m.onSample(0.03, 4);
  EXPECT_FALSE(r.deliver);
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kDuplicate);
  EXPECT_FALSE(m.onSample(0.5, 4).detection);  // rate-limited
  EXPECT_TRUE(m.onSample(1.5, 4).detection);
  EXPECT_EQ(m.duplicates(), 3u);
}

TEST(ActuatorTrackingMonitor, ReportsPersistentErrorsOncePerEpisode) {
  ActuatorTrackingMonitor m({0.01, 0.024});
  EXPECT_TRUE(m.update(0.0, {0.1, 0.0}, {0.095, 0.0}).empty());  // within tolerance
  EXPECT_TRUE(m.update(kT, {0.1, 0.0}, {0.05, 0.0}).empty());
  EXPECT_TRUE(m.update(2 * kT, {0.1, 0.0}, {0.05, 0.0}).empty());
  auto d = m.update(4 * kT, {0.1, 0.0}, {0.05, 0.0});  // 24 ms of error
  ASSERT_EQ(d.size(), 1u);
  EXPECT_EQ(d[0].subject, "fin");
  EXPECT_EQ(d[0].signal, DetectionSignal::kActuatorTracking);
  EXPECT_TRUE(m.update(5 * kT, {0.1, 0.0}, {0.05, 0.0}).empty());
  EXPECT_TRUE(m.update(6 * kT, {0.1, 0.0}, {0.1, 0.0}).empty());  // recovered, re-armed
  m.update(7 * kT, {0.1, 0.0}, {0.1, 0.5});
  EXPECT_EQ(m.update(10 * kT, {0.1, 0.0}, {0.1, 0.5}).at(0).subject, "cavitator");
}

TEST(ResidualMonitor, NeedsConsecutiveExceedancesAndReportsOncePerEpisode) {
  ResidualMonitor m({{0.01, 1.0, 1.0, 1.0}, 3});
  const std::array<double, 4> p{0, 0, 0, 0};
  EXPECT_FALSE(m.update(0, {0.02, 0, 0, 0}, p));
  EXPECT_FALSE(m.update(1, {0.0, 0, 0, 0}, p));  // streak broken
  EXPECT_FALSE(m.update(2, {0.02, 0, 0, 0}, p));
  EXPECT_FALSE(m.update(3, {0.02, 0, 0, 0}, p));
  auto d = m.update(4, {0.03, 0, 0, 0}, p);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->subject, "z");
  EXPECT_EQ(d->signal, DetectionSignal::kModelResidual);
  EXPECT_FALSE(m.update(5, {0.03, 0, 0, 0}, p));
  for (int k = 6; k < 9; ++k) EXPECT_FALSE(m.update(k, p, p));  // episode ends
  for (int k = 9; k < 11; ++k) EXPECT_FALSE(m.update(k, {0, 0, 0, 5.0}, p));
  d = m.update(11, {0, 0, 0, 5.0}, p);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->subject, "q");
}

TEST(SampleValidator, ARejectionHiddenByTheStaleTransitionIsReportedNext) {
  SampleValidatorConfig cfg;
  cfg.hold_max_s = 0.016;
  SampleValidator v(cfg);
  v.onSample(0.0, 0.0, kGood, kAllValid);
  auto bad = kGood;
  bad[1] = std::nan("");
  auto r = v.onSample(0.1, 0.1, bad, kAllValid);  // first rejection, already past the hold time
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kSampleStale);
  r = v.onSample(0.108, 0.108, bad, kAllValid);
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kSampleRejected);
  EXPECT_EQ(r.detection->subject, "w");
  EXPECT_FALSE(v.onSample(0.116, 0.116, bad, kAllValid).detection);
}

TEST(DeadlineMonitor, OneDetectionPerRunOfMissesAndRecoveryWhenSamplesReturn) {
  DeadlineMonitor m("command", "actuator-gateway");
  EXPECT_FALSE(m.update(0.008, 0, 1).detection);  // samples, no miss
  auto r = m.update(0.016, 0, 2);
  EXPECT_FALSE(r.detection);
  EXPECT_FALSE(r.recovered);
  r = m.update(0.024, 1, 2);  // the listener counted a miss
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kDeadlineMissed);
  EXPECT_EQ(r.detection->subject, "command");
  EXPECT_EQ(r.detection->t_s, 0.024);
  EXPECT_NE(r.detection->reaction.find("actuator-gateway"), std::string::npos);
  EXPECT_TRUE(m.missing());
  EXPECT_FALSE(m.update(0.032, 3, 2).detection);  // the same run: not reported again
  r = m.update(0.040, 4, 3);                      // a sample but also a new miss: still missing
  EXPECT_FALSE(r.detection);
  EXPECT_FALSE(r.recovered);
  r = m.update(0.048, 4, 4);
  EXPECT_TRUE(r.recovered);
  EXPECT_FALSE(m.missing());
  EXPECT_FALSE(m.update(0.056, 4, 4).recovered);  // reported once
  r = m.update(0.064, 5, 4);                      // a new run
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->t_s, 0.064);
}

TEST(WriterLivelinessMonitor, EveryLossIsReportedAndRecoveryWhenAWriterIsAliveAgain) {
  WriterLivelinessMonitor m("command", "mpc", "actuator-gateway");
  auto r = m.update(0.0, 0, 1);  // the first match: alive, nothing to report
  EXPECT_FALSE(r.detection);
  EXPECT_FALSE(r.recovered);
  r = m.update(0.2, 1, 1);  // lease expired
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->signal, DetectionSignal::kLivelinessLost);
  EXPECT_EQ(r.detection->subject, "mpc");
  EXPECT_EQ(r.detection->t_s, 0.2);
  EXPECT_NE(r.detection->reaction.find("actuator-gateway: the writer of command (mpc)"), std::string::npos);
  EXPECT_TRUE(m.lost());
  EXPECT_FALSE(m.update(0.208, 1, 1).detection);  // the same loss: once
  r = m.update(0.5, 1, 2);                        // a restarted writer matched
  EXPECT_TRUE(r.recovered);
  EXPECT_FALSE(m.lost());
  EXPECT_FALSE(m.update(0.508, 1, 2).recovered);  // reported once
  r = m.update(0.9, 2, 2);                        // lost again
  ASSERT_TRUE(r.detection);
  EXPECT_EQ(r.detection->t_s, 0.9);
}

TEST(CanTransmitMonitor, OneDetectionPerRunOfFailedFrames) {
  CanTransmitMonitor m;
  EXPECT_FALSE(m.update(0.0, false, "x"));
  auto d = m.update(0.008, true, "gateway: CAN frame not sent");
  ASSERT_TRUE(d);
  EXPECT_EQ(d->signal, DetectionSignal::kCanTxError);
  EXPECT_EQ(d->subject, "can");
  EXPECT_EQ(d->reaction, "gateway: CAN frame not sent");
  EXPECT_FALSE(m.update(0.016, true, "x"));
  EXPECT_FALSE(m.update(0.024, false, "x"));
  EXPECT_TRUE(m.update(0.032, true, "x"));
  EXPECT_EQ(m.failed(), 3u);
}
