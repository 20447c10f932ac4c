#include <gtest/gtest.h>

#include <cmath>

#include "scv/faults/appliers.hpp"

using namespace scv::faults;

namespace {
FaultSpec spec(const std::string& id, const std::string& kind, const std::string& target, double start,
               std::optional<double> dur = std::nullopt, std::map<std::string, double> p = {}) {
  return FaultSpec{id, kind, target, start, dur, std::move(p)};
}
constexpr double kT = 0.008;
// Pushes sample k at k*T and pops at the same tick (the writer's loop), returning the delivery log.
std::vector<std::pair<int, int>> run(CommFaultQueue<int>& q, int n, int extra_ticks = 0) {
  std::vector<std::pair<int, int>> log;  // (tick delivered, sample)
  for (int k = 0; k < n + extra_ticks; ++k) {
    if (k < n) q.push(k, k * kT);
    for (int s : q.popReady(k * kT)) log.emplace_back(k, s);
  }
  return log;
}
}  // namespace

TEST(CommFaults, WithoutFaultsEverySampleIsDeliveredAtOnceInOrder) {
  CommFaultQueue<int> q("sensor", {spec("x", "comm.drop", "command", 0.0, std::nullopt, {{"probability", 1.0}})}, 1);
  EXPECT_TRUE(q.schedule().faults().empty());  // other topics' faults are not this queue's
  const auto log = run(q, 50);
  ASSERT_EQ(log.size(), 50u);
  for (int k = 0; k < 50; ++k) EXPECT_EQ(log[k], std::make_pair(k, k));
}

TEST(CommFaults, DropLosesAboutTheGivenFractionOnlyWhileActive) {
  CommFaultQueue<int> q("truth", {spec("d", "comm.drop", "truth", 9.5 * kT, 1000 * kT, {{"probability", 0.3}})}, 5);
  const auto log = run(q, 1020);
  int delivered_in_fault = 0;
  for (auto [tick, s] : log) {
    EXPECT_EQ(tick, s);
    if (s >= 10 && s < 1010) ++delivered_in_fault;
  }
  EXPECT_EQ(q.dropped(), 1000u - delivered_in_fault);
  // Binomial(1000, 0.3): sd 14.5; 5 sd.
  EXPECT_NEAR(static_cast<double>(q.dropped()), 300.0, 5 * 14.5);
  EXPECT_EQ(log.size(), 1020u - q.dropped());
}

TEST(CommFaults, DelayDeliversLaterInBenchTimeAndKeepsOrderWhenItEnds) {
  CommFaultQueue<int> q("command", {spec("d", "comm.delay", "command", 4.5 * kT, 5 * kT, {{"delay_s", 3 * kT}})}, 1);
  const auto log = run(q, 20, 5);
  ASSERT_EQ(log.size(), 20u);
  for (std::size_t i = 0; i < log.size(); ++i) EXPECT_EQ(log[i].second, static_cast<int>(i));  // order kept
  for (auto [tick, s] : log) {
    const int expected = s < 5 ? s : s < 10 ? s + 3 : s < 12 ? 12 : s;  // 24 ms late, then behind the last delayed
    EXPECT_EQ(tick, expected) << s;
  }
}

// The writer's own delay (push's extra_delay_s: compute.mpc_delay in lockstep) delays like
// comm.delay and keeps order when it ends; the comm faults of the topic still decide by push time.
TEST(CommFaults, WritersOwnDelayDeliversLaterAndKeepsOrder) {
  CommFaultQueue<int> q("command", {}, 1);
  std::vector<std::pair<int, int>> log;
  for (int k = 0; k < 25; ++k) {
    if (k < 20) q.push(k, k * kT, k >= 5 && k < 10 ? 2 * kT : 0.0);
    for (int s : q.popReady(k * kT)) log.emplace_back(k, s);
  }
  ASSERT_EQ(log.size(), 20u);
  for (std::size_t i = 0; i < log.size(); ++i) EXPECT_EQ(log[i].second, static_cast<int>(i));
  for (auto [tick, s] : log) {
    const int expected = s < 5 ? s : s < 10 ? s + 2 : s < 11 ? 11 : s;  // 9 is due at 11, so is 10
    EXPECT_EQ(tick, expected) << s;
  }
  // added to a comm.delay of the same sample
  CommFaultQueue<int> d("command", {spec("d", "comm.delay", "command", 0.0, std::nullopt, {{"delay_s", kT}})}, 1);
  d.push(7, 0.0, 2 * kT);
  EXPECT_TRUE(d.popReady(2 * kT).empty());
  EXPECT_EQ(d.popReady(3 * kT), std::vector<int>{7});
}

TEST(CommFaults, DuplicateDeliversTheSameSampleTwiceBackToBack) {
  CommFaultQueue<int> q("actuator",
                        {spec("d", "comm.duplicate", "actuator", 0.0, std::nullopt, {{"probability", 1.0}})}, 1);
  const auto log = run(q, 10);
  ASSERT_EQ(log.size(), 20u);
  for (int k = 0; k < 10; ++k) {
    EXPECT_EQ(log[2 * k].second, k);
    EXPECT_EQ(log[2 * k + 1].second, k);
  }
  EXPECT_EQ(q.duplicated(), 10u);
}

TEST(CommFaults, ReorderSwapsASampleWithItsSuccessorAndLosesNothing) {
  CommFaultQueue<int> q("sensor", {spec("r", "comm.reorder", "sensor", 0.0, 199.5 * kT, {{"probability", 0.25}})}, 9);
  const auto log = run(q, 220, 2);
  ASSERT_EQ(log.size(), 220u);
  std::vector<int> order;
  for (auto [tick, s] : log) order.push_back(s);
  std::vector<int> sorted = order;
  std::sort(sorted.begin(), sorted.end());
  for (int k = 0; k < 220; ++k) EXPECT_EQ(sorted[k], k);  // every sample exactly once
  int inversions = 0;
  for (std::size_t i = 1; i < order.size(); ++i) {
    if (order[i] < order[i - 1]) {
      ++inversions;
      EXPECT_EQ(order[i - 1] - order[i], 1) << "a held sample comes right after its successor";
    }
  }
  EXPECT_GT(inversions, 20);
  EXPECT_GT(q.reordered(), 20u);
  for (std::size_t i = 1; i < order.size(); ++i)
    if (order[i] >= 200 && order[i - 1] >= 200) {
      EXPECT_LT(order[i - 1], order[i]);  // fault over: in order
    }
}

TEST(CommFaults, ReorderIsAPairwiseSwapAndAHeldSampleIsReleasedWhenTheFaultEnds) {
  CommFaultQueue<int> q("sensor", {spec("r", "comm.reorder", "sensor", 0.0, 2.5 * kT, {{"probability", 1.0}})}, 1);
  q.push(0, 0.0);
  EXPECT_TRUE(q.popReady(0.0).empty());  // held behind the next sample
  q.push(1, kT);                         // picked too, but a sample behind a held one is released
  EXPECT_EQ(q.popReady(kT), (std::vector<int>{1, 0}));
  q.push(2, 2 * kT);
  EXPECT_TRUE(q.popReady(2 * kT).empty());
  EXPECT_EQ(q.inFlight(), 1u);
  EXPECT_EQ(q.popReady(3 * kT), (std::vector<int>{2}));  // the fault ended at 2.5 T: no successor needed
}

TEST(CommFaults, DecisionsAreDeterministicGivenSeedAndTopic) {
  auto trace = [](uint64_t seed, const std::string& topic) {
    CommFaultQueue<int> q(topic,
                          {spec("d", "comm.drop", topic, 0.0, std::nullopt, {{"probability", 0.5}}),
                           spec("u", "comm.duplicate", topic, 0.0, std::nullopt, {{"probability", 0.5}})},
                          seed);
    return run(q, 300);
  };
  EXPECT_EQ(trace(1, "sensor"), trace(1, "sensor"));
  EXPECT_NE(trace(1, "sensor"), trace(2, "sensor"));
  EXPECT_NE(trace(1, "sensor"), trace(1, "truth"));  // topics draw independent sequences
}

TEST(CommFaults, UnknownTopicIsRejectedWithTheValidOnes) {
  try {
    CommFaultQueue<int> q("sensors", {}, 1);
    FAIL();
  } catch (const FaultError& e) {
    EXPECT_NE(std::string(e.what()).find("valid topics: truth, sensor, command, actuator"), std::string::npos);
  }
}
