#include <gtest/gtest.h>

#include <cmath>

#include "scv/hil/metrics.hpp"

using scv::control::ControllerStatus;
using scv::hil::MetricsSample;
using scv::hil::ReferenceSpec;
using scv::hil::RunMetrics;
using scv::hil::RunSummary;
using scv::hil::Vec4;

namespace {
ReferenceSpec step(double amplitude = 1.0, double start = 0.0, double offset = 0.0) {
  ReferenceSpec s;
  s.type = "step";
  s.amplitude_m = amplitude;
  s.start_s = start;
  s.offset_m = offset;
  return s;
}
MetricsSample at(double t, double z, double zr, double force = 0.0, bool contact = false,
                 ControllerStatus st = ControllerStatus::kOk, double solve = 0.0, bool miss = false) {
  MetricsSample s;
  s.t = t;
  s.truth = Vec4(z, 0, 0, 0);
  s.reference = Vec4(zr, 0, 0, 0);
  s.planing_force_N = force;
  s.contact = contact;
  s.status = st;
  s.solve_time_ms = solve;
  s.deadline_miss = miss;
  return s;
}
}  // namespace

TEST(RunMetrics, HandComputedStepSeries) {
  // z = 0, 0.5, 1.1, 0.97, 1.01, 1.0 at t = 0, 0.1, ..., 0.5; reference 1 m from t = 0.
  // |z - 1| = 1, .5, .1, .03, .01, 0: the 2 % band (0.02) holds from t = 0.4 on.
  // overshoot = 0.1 / 1 = 10 %; errors^2 sum = 1 + .25 + .01 + .0009 + .0001 = 1.261 over 6 steps.
  RunMetrics m(step());
  const double z[] = {0, 0.5, 1.1, 0.97, 1.01, 1.0};
  for (int i = 0; i < 6; ++i) m.add(at(0.1 * i, z[i], 1.0));
  const RunSummary s = m.summary();
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_NEAR(*s.settling_time_s, 0.4, 1e-15);
  ASSERT_TRUE(s.overshoot_pct.has_value());
  EXPECT_NEAR(*s.overshoot_pct, 10.0, 1e-12);
  ASSERT_TRUE(s.rms_depth_error_m.has_value());
  EXPECT_NEAR(*s.rms_depth_error_m, std::sqrt(1.261 / 6.0), 1e-15);
  EXPECT_EQ(s.control_steps, 6);
}

TEST(RunMetrics, SettlingIsMeasuredFromTheStepTimeAndIgnoresEarlierSamples) {
  // Step of -2 m from offset 1 at t = 0.2: final -1, band 0.04. Samples before the step are far
  // from the final value but must not count; the undershoot below -1 is the overshoot.
  RunMetrics m(step(-2.0, 0.2, 1.0));
  const double t[] = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6};
  const double z[] = {1.0, 1.0, 0.0, -1.3, -0.95, -1.03, -1.0};
  for (int i = 0; i < 7; ++i) m.add(at(t[i], z[i], t[i] >= 0.2 ? -1.0 : 1.0));
  const RunSummary s = m.summary();
  ASSERT_TRUE(s.settling_time_s.has_value());
  EXPECT_NEAR(*s.settling_time_s, 0.5 - 0.2, 1e-15);  // -0.95 is 0.05 outside, -1.03 is inside
  EXPECT_NEAR(*s.overshoot_pct, 0.3 / 2.0 * 100.0, 1e-12);
}

TEST(RunMetrics, NeverSettlingIsNullAndNoOvershootIsZero) {
  RunMetrics m(step());
  const double z[] = {0, 0.3, 0.6, 0.9, 0.97};  // still outside the band at the end
  for (int i = 0; i < 5; ++i) m.add(at(0.1 * i, z[i], 1.0));
  const RunSummary s = m.summary();
  EXPECT_FALSE(s.settling_time_s.has_value());
  ASSERT_TRUE(s.overshoot_pct.has_value());
  EXPECT_EQ(*s.overshoot_pct, 0.0);
}

TEST(RunMetrics, SineReferenceHasNoSettlingOrOvershoot) {
  ReferenceSpec sine;
  sine.type = "sine";
  sine.frequency_hz = 1.0;
  RunMetrics m(sine);
  m.add(at(0.0, 0.0, 0.0));
  m.add(at(0.1, 0.5, 0.6));
  const RunSummary s = m.summary();
  EXPECT_FALSE(s.settling_time_s.has_value());
  EXPECT_FALSE(s.overshoot_pct.has_value());
  EXPECT_NEAR(*s.rms_depth_error_m, std::sqrt(0.01 / 2), 1e-15);
}

TEST(RunMetrics, ContactsForcesStatusesDeadlinesAndSolveTimes) {
  RunMetrics m(step());
  const bool contact[] = {true, true, false, false, true, false, true, true};
  const double force[] = {10, -250.5, 0, 0, 30, 0, 100, 5};
  for (int i = 0; i < 8; ++i)
    m.add(at(0.008 * i, 0, 1, force[i], contact[i], i < 3 ? ControllerStatus::kNotReady : ControllerStatus::kOk, 0.0,
             i == 5));
  for (int i = 0; i < 2; ++i) m.add(at(0.1 + i, 0, 1, 0, false, ControllerStatus::kInvalidInput));
  const RunSummary s = m.summary();
  EXPECT_EQ(s.wall_contacts, 3);  // entries at steps 0, 4, 6
  EXPECT_EQ(s.peak_planing_force_N, 250.5);
  EXPECT_EQ(s.deadline_misses, 1);
  EXPECT_EQ(s.status_counts.at("not_ready"), 3);
  EXPECT_EQ(s.status_counts.at("ok"), 5);
  EXPECT_EQ(s.status_counts.at("invalid_input"), 2);
  EXPECT_EQ(s.status_counts.at("fallback"), 0);
}

TEST(RunMetrics, NearestRankPercentiles) {
  RunMetrics m(step());
  // 1..100 ms shuffled: p50 = 50, p99 = 99, max = 100
  for (int i = 0; i < 100; ++i)
    m.add(at(i, 0, 1, 0, false, ControllerStatus::kOk, static_cast<double>((i * 37) % 100 + 1)));
  const RunSummary s = m.summary();
  EXPECT_EQ(*s.solve_time_ms.p50, 50.0);
  EXPECT_EQ(*s.solve_time_ms.p99, 99.0);
  EXPECT_EQ(*s.solve_time_ms.max, 100.0);
  EXPECT_EQ(*scv::hil::percentile({3.0}, 99.0), 3.0);
  EXPECT_EQ(*scv::hil::percentile({4.0, 1.0, 3.0, 2.0}, 50.0), 2.0);
  EXPECT_FALSE(scv::hil::percentile({}, 50.0).has_value());
}

TEST(RunMetrics, EmptyRunGivesNullsAndZeros) {
  const RunSummary s = RunMetrics(step()).summary();
  EXPECT_EQ(s.control_steps, 0);
  EXPECT_FALSE(s.settling_time_s || s.overshoot_pct || s.rms_depth_error_m || s.solve_time_ms.p50);
}

TEST(RunMetrics, JsonHasTheSummaryFieldsInOrderWithNulls) {
  RunMetrics m(step());
  m.add(at(0.0, 0.0, 1.0, 0, false, ControllerStatus::kOk, 0.25));
  const std::string j = scv::hil::summaryToJson(m.summary()).dump(0);
  const char* keys[] = {"\"settling_time_s\":null",
                        "\"overshoot_pct\":0",
                        "\"peak_planing_force_N\":0",
                        "\"wall_contacts\":0",
                        "\"rms_depth_error_m\":1",
                        "\"control_steps\":1",
                        "\"deadline_misses\":0",
                        "\"solve_time_ms\":{\"p50\":0.25,\"p99\":0.25,\"max\":0.25}",
                        "\"controller_status\":{\"ok\":1,",
                        "\"max_abs_delta_rad\":[0,0]",
                        "\"max_abs_delta_rate_rad_s\":[0,0]",
                        "\"actuator_clipped_steps\":0"};
  std::size_t pos = 0;
  for (const char* k : keys) {
    const std::size_t p = j.find(k);
    ASSERT_NE(p, std::string::npos) << k << " in " << j;
    EXPECT_GE(p, pos) << k;
    pos = p;
  }
}

// The command's size and rate and the actuator's clips, by hand: commands (fin, cavitator)
// (0.1, -0.2), (0.3, -0.2), (0.25, 0.4) at T = 0.01 s from the initial command (0, -0.1):
// |u| max 0.3 / 0.4; rates |0.1|/T, |0.2|/T, |0.05|/T -> 20 rad/s (fin, the second step) and
// |-0.1|, 0, |0.6| -> 60 rad/s (cavitator, the third step).
TEST(RunMetrics, CommandSizeRateAndActuatorClips) {
  RunMetrics m(step(), 0.01, scv::hil::Vec2(0.0, -0.1));
  const double u[3][2] = {{0.1, -0.2}, {0.3, -0.2}, {0.25, 0.4}};
  for (int i = 0; i < 3; ++i) {
    MetricsSample s = at(0.01 * i, 0.0, 1.0);
    s.command = scv::hil::Vec2(u[i][0], u[i][1]);
    m.add(s);
  }
  // control step 0 clipped on two ticks (counts once), 1 not, 2 clipped
  m.addActuator(0, true);
  m.addActuator(0, true);
  m.addActuator(1, false);
  m.addActuator(2, true);
  const RunSummary r = m.summary();
  ASSERT_TRUE(r.max_abs_delta_rad && r.max_abs_delta_rate_rad_s);
  EXPECT_DOUBLE_EQ((*r.max_abs_delta_rad)[0], 0.3);
  EXPECT_DOUBLE_EQ((*r.max_abs_delta_rad)[1], 0.4);
  EXPECT_NEAR((*r.max_abs_delta_rate_rad_s)[0], 20.0, 1e-12);
  EXPECT_NEAR((*r.max_abs_delta_rate_rad_s)[1], 60.0, 1e-12);
  EXPECT_EQ(r.actuator_clipped_steps, 2);
  const std::string j = scv::hil::summaryToJson(r).dump(0);
  EXPECT_NE(j.find("\"actuator_clipped_steps\":2"), std::string::npos) << j;
  EXPECT_NE(j.find("\"max_abs_delta_rad\":[0.3,0.4]"), std::string::npos) << j;
  // Without the initial command the rate starts at the second step, and without T it is taken
  // from the samples' times: steps 0 and 2 only, 0.02 s apart.
  RunMetrics n(step());
  for (int i = 0; i < 3; i += 2) {
    MetricsSample s = at(0.01 * i, 0.0, 1.0);
    s.command = scv::hil::Vec2(u[i][0], u[i][1]);
    n.add(s);
  }
  const RunSummary q = n.summary();
  EXPECT_NEAR((*q.max_abs_delta_rate_rad_s)[0], 7.5, 1e-12);  // |0.25 - 0.1| / 0.02
  EXPECT_NEAR((*q.max_abs_delta_rate_rad_s)[1], 30.0, 1e-12);
  EXPECT_EQ(q.actuator_clipped_steps, 0);
  EXPECT_FALSE(RunMetrics(step()).summary().max_abs_delta_rad.has_value());  // null with no step
}
