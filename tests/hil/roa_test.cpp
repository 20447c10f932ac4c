// scvbench roa's search and criterion: the scan + bisection against synthetic predicates (monotone,
// all-pass, all-fail, non-monotone), the settle criterion on hand-made summaries, and one real
// search with the saturation-aware baseline on hil-step.yaml at a coarse resolution.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <string>

#include "scv/common/config.hpp"
#include "scv/hil/roa.hpp"

using scv::hil::findLargestPassing;
using scv::hil::RoaProbe;

namespace {
std::string scenarioPath(const std::string& name) { return std::string(SCV_CONFIG_DIR) + "/scenarios/" + name; }
}  // namespace

TEST(RoaSearch, MonotonePredicateIsBracketedToTheResolution) {
  const double threshold = 1.234;
  int calls = 0;
  const auto s = findLargestPassing(
      [&](RoaProbe& p) {
        ++calls;
        p.pass = p.amplitude_m <= threshold;
      },
      5.0, 0.01);
  EXPECT_LE(s.largest_pass_m, threshold);
  EXPECT_GT(s.largest_pass_m, threshold - 0.01);
  ASSERT_TRUE(s.smallest_fail_m && s.first_scan_failure_m);
  EXPECT_GT(*s.smallest_fail_m, threshold);
  EXPECT_LE(*s.smallest_fail_m - s.largest_pass_m, 0.01);
  EXPECT_EQ(*s.first_scan_failure_m, 1.5);  // scan 0.5, 1.0, 1.5: the first failure
  // 3 scan probes, then bisecting a 0.5 m bracket to 0.01 m: ceil(log2(50)) = 6
  EXPECT_EQ(calls, 9);
  ASSERT_EQ(s.probes.size(), 9u);
  EXPECT_EQ(s.probes[2].phase, "scan");
  EXPECT_EQ(s.probes[3].phase, "bisect");
  EXPECT_EQ(s.probes[3].amplitude_m, 1.25);
}

TEST(RoaSearch, AllPassGivesTheMaximumAndAllFailZero) {
  const auto all = findLargestPassing([](RoaProbe& p) { p.pass = true; }, 2.0, 0.1, 4);
  EXPECT_EQ(all.largest_pass_m, 2.0);
  EXPECT_FALSE(all.smallest_fail_m);
  EXPECT_FALSE(all.first_scan_failure_m);
  EXPECT_EQ(all.probes.size(), 4u);
  const auto none = findLargestPassing([](RoaProbe& p) { p.pass = false; }, 2.0, 0.1, 4);
  EXPECT_EQ(none.largest_pass_m, 0.0);
  ASSERT_TRUE(none.first_scan_failure_m);
  EXPECT_EQ(*none.first_scan_failure_m, 0.5);
  EXPECT_LE(*none.smallest_fail_m, 0.1);  // bisected from [0, 0.5] down to the resolution
}

TEST(RoaSearch, NonMonotonePredicateStopsAtTheScansFirstFailure) {
  // passes on [0, 1.1] and again on [2, 3]: the search reports the first region only, and the
  // scan's first failure (1.5) tells where the assumption was applied
  const auto s = findLargestPassing(
      [](RoaProbe& p) { p.pass = p.amplitude_m <= 1.1 || (p.amplitude_m >= 2 && p.amplitude_m <= 3); }, 5.0, 0.05);
  EXPECT_LE(s.largest_pass_m, 1.1);
  EXPECT_GT(s.largest_pass_m, 1.05);
  EXPECT_EQ(*s.first_scan_failure_m, 1.5);
}

TEST(RoaSearch, BadArgumentsThrow) {
  auto p = [](RoaProbe& q) { q.pass = true; };
  EXPECT_THROW(findLargestPassing(p, 0.0, 0.01), std::invalid_argument);
  EXPECT_THROW(findLargestPassing(p, 1.0, -0.01), std::invalid_argument);
  EXPECT_THROW(findLargestPassing(p, 1.0, 0.01, 0), std::invalid_argument);
}

TEST(RoaCriterion, EachConditionFailsOnItsOwn) {
  scv::hil::RunSummary s;
  s.settling_time_s = 0.5;
  s.rms_depth_error_m = 0.3;
  s.peak_planing_force_N = 10.0;
  s.max_abs_delta_rad = std::array<double, 2>{0.1, 0.2};
  s.status_counts["invalid_input"] = 0;
  std::string why;
  EXPECT_TRUE(scv::hil::settleCriterion(s, 1.2, &why)) << why;
  EXPECT_FALSE(scv::hil::settleCriterion(s, 0.4, &why));
  EXPECT_NE(why.find("late"), std::string::npos);
  auto t = s;
  t.settling_time_s.reset();
  EXPECT_FALSE(scv::hil::settleCriterion(t, 1.2, &why));
  EXPECT_NE(why.find("not settled"), std::string::npos);
  t = s;
  t.status_counts["invalid_input"] = 3;
  EXPECT_FALSE(scv::hil::settleCriterion(t, 1.2, &why));
  EXPECT_NE(why.find("invalid_input"), std::string::npos);
  t = s;
  t.peak_planing_force_N = INFINITY;
  EXPECT_FALSE(scv::hil::settleCriterion(t, 1.2, &why));
  EXPECT_NE(why.find("non-finite"), std::string::npos);
}

TEST(Roa, BaselineOnHilStepHasAFinitePositiveRegionAndTheJsonLayout) {
  scv::hil::RoaOptions o;
  o.controllers = {"baseline"};
  o.resolution_m = 0.25;
  const auto r = scv::hil::runRoa(scenarioPath("hil-step.yaml"), o);
  ASSERT_EQ(r.controllers.size(), 1u);
  EXPECT_DOUBLE_EQ(r.settle_limit_s, 0.8 * 1.5);
  for (const auto* s : {&r.controllers[0].down, &r.controllers[0].up}) {
    EXPECT_GE(s->largest_pass_m, 1.0);  // it settles the 1 m step (control_baseline_tests)
    EXPECT_LT(s->largest_pass_m, 5.0);  // and not everything: a failure was found
    ASSERT_TRUE(s->smallest_fail_m);
    EXPECT_LE(*s->smallest_fail_m - s->largest_pass_m, 0.25);
  }
  const YAML::Node j = YAML::Load(scv::hil::roaToJson(r).dump());
  EXPECT_EQ(j["scenario"].as<std::string>(), "hil-step");
  EXPECT_DOUBLE_EQ(j["criterion"]["settle_limit_s"].as<double>(), 1.2);
  EXPECT_TRUE(j["criterion"]["monotonicity_assumed"].as<bool>());
  EXPECT_EQ(j["search"]["resolution_m"].as<double>(), 0.25);
  for (const char* d : {"down", "up"}) {
    const YAML::Node e = j["controllers"]["baseline"][d];
    ASSERT_TRUE(e.IsMap()) << d;
    EXPECT_GT(e["amplitude_m"].as<double>(), 0.0);
    EXPECT_TRUE(e["first_scan_failure_m"].IsScalar());
    ASSERT_TRUE(e["runs"].IsSequence());
    EXPECT_GE(e["runs"].size(), 3u);
    EXPECT_TRUE(e["runs"][0]["settled"].as<bool>());
    EXPECT_EQ(e["runs"][0]["phase"].as<std::string>(), "scan");
    EXPECT_TRUE(e["runs"][0]["settling_time_s"].IsScalar());
  }
  const std::string md = scv::hil::roaMarkdown(r);
  EXPECT_NE(md.find("| baseline |"), std::string::npos) << md;
}

TEST(Roa, BadInputIsRefusedBeforeTheFirstRun) {
  scv::hil::RoaOptions o;
  o.controllers = {"baseline", "pid"};
  EXPECT_THROW(scv::hil::runRoa(scenarioPath("hil-step.yaml"), o), std::invalid_argument);
  o.controllers = {"baseline"};
  try {
    scv::hil::runRoa(scenarioPath("hil-sine-2pi.yaml"), o);
    FAIL();
  } catch (const scv::common::ConfigError& e) {
    EXPECT_EQ(e.key, "reference.type");
    EXPECT_GT(e.line, 0);
  }
}
