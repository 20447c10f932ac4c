// lmpc: the constrained linear MPC. Its configuration (strict mpc.lmpc), the factory, the limits
// taken from the scenario's actuator section, and the defined reactions (infeasible, timeout).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "scv/common/config.hpp"
#include "scv/control/lmpc.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

using namespace scv::control;

namespace {
std::string stepScenario() { return std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml"; }

// The documented actuator defaults (docs/hil.md: +-0.5 rad, 10 rad/s) switched on for both channels.
const std::vector<std::string> kLimitsOn = {"actuator.fin.travel_limit=true", "actuator.fin.rate_limit=true",
                                            "actuator.cavitator.travel_limit=true",
                                            "actuator.cavitator.rate_limit=true", "mpc.controller=lmpc"};

std::string writeScenario(const std::string& name, const std::string& mpc_section) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "scv_lmpc_test";
  std::filesystem::create_directories(dir);
  const std::filesystem::path p = dir / name;
  std::ifstream in(stepScenario());
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto at = text.find("mpc:\n");
  text = text.substr(0, at) + mpc_section;
  std::ofstream(p) << text;
  return p.string();
}

ControlInput input(long k, const Eigen::Vector4d& x) {
  ControlInput in;
  in.step = k;
  in.t = 0.008 * static_cast<double>(k);
  in.x = x;
  in.x_ref << 1.0, 0.0, 0.0, 0.0;
  return in;
}
}  // namespace

TEST(LmpcConfig, DefaultsAreTheDocumentedOnes) {
  const LmpcConfig c = parseLmpcConfig(YAML::Node(), "x.yaml");
  EXPECT_EQ(c.horizon, 25);
  EXPECT_EQ(c.q_weights, Eigen::Vector4d(10.0, 0.1, 10.0, 0.01));
  EXPECT_EQ(c.r_weights, Eigen::Vector2d(0.1, 0.1));
  EXPECT_EQ(c.terminal_weight, "riccati");
  EXPECT_EQ(c.design_vertex, -1);
  EXPECT_EQ(c.time_budget_ms, 2.0);
  EXPECT_TRUE(c.warm_start);
}

namespace {
// loadScenario(path) fails with a ConfigError naming the file, `key` and a source line.
void expectConfigErrorAt(const std::string& path, const std::string& key) {
  try {
    (void)scv::hil::loadScenario(path);
    ADD_FAILURE() << "no error for " << key;
  } catch (const scv::common::ConfigError& e) {
    EXPECT_EQ(e.file, path);
    EXPECT_EQ(e.key, key);
    EXPECT_GT(e.line, 0);
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(LmpcConfig, UnknownKeyNamesFileKeyAndLine) {
  expectConfigErrorAt(writeScenario("unknown.yaml", "mpc:\n  controller: lmpc\n  lmpc:\n    horizn: 20\n"),
                      "mpc.lmpc.horizn");
}

TEST(LmpcConfig, IllTypedValueNamesFileKeyAndLine) {
  expectConfigErrorAt(writeScenario("badtype.yaml", "mpc:\n  controller: lmpc\n  lmpc:\n    horizon: ten\n"),
                      "mpc.lmpc.horizon");
  const std::string bad_weight =
      writeScenario("badweight.yaml", "mpc:\n  controller: lmpc\n  lmpc:\n    r_weights: [0.1, 0]\n");
  EXPECT_THROW((void)scv::hil::loadScenario(bad_weight), scv::common::ConfigError);
  const std::string bad_terminal =
      writeScenario("badterminal.yaml", "mpc:\n  controller: lmpc\n  lmpc:\n    terminal_weight: big\n");
  EXPECT_THROW((void)scv::hil::loadScenario(bad_terminal), scv::common::ConfigError);
}

TEST(LmpcController, ContextCarriesTheScenarioActuatorLimits) {
  const auto s = scv::hil::loadScenario(stepScenario(),
                                        {"actuator.fin.travel_limit=true", "actuator.fin.travel_min_rad=-0.3",
                                         "actuator.cavitator.rate_limit=true", "actuator.cavitator.rate_max_rad_s=8"});
  const ControllerContext ctx = scv::hil::controllerContext(s);
  EXPECT_TRUE(ctx.limits.channel[0].travel_limit);
  EXPECT_EQ(ctx.limits.channel[0].travel_min_rad, -0.3);
  EXPECT_FALSE(ctx.limits.channel[0].rate_limit);
  EXPECT_FALSE(ctx.limits.channel[1].travel_limit);
  EXPECT_TRUE(ctx.limits.channel[1].rate_limit);
  EXPECT_EQ(ctx.limits.channel[1].rate_max_rad_s, 8.0);
}

TEST(LmpcController, FactoryBuildsItAndVirtualTimeSwitchesTheBudgetOff) {
  const auto s = scv::hil::loadScenario(stepScenario(), kLimitsOn);
  const ControllerContext ctx = scv::hil::controllerContext(s);
  const auto real = makeController("lmpc", s.mpc, ctx, ControllerOptions{.virtual_time = false});
  EXPECT_EQ(real->name(), "lmpc");
  EXPECT_EQ(real->wallClockBudgetMs(), 2.0);
  const auto virt = makeController("lmpc", s.mpc, ctx, ControllerOptions{.virtual_time = true});
  EXPECT_EQ(virt->wallClockBudgetMs(), 0.0);
}

// Trim outside the travel range: no first move satisfies both travel and rate. The reaction is
// defined: move toward the range at the rate limit, status infeasible, until the range is reached.
TEST(LmpcController, InfeasibleFirstMoveMovesTowardTheRangeAtTheRateLimit) {
  const auto s = scv::hil::loadScenario(stepScenario(), kLimitsOn);
  ControllerContext ctx = scv::hil::controllerContext(s);
  const double trim = ctx.model.u_trim[0];
  ctx.limits.channel[0].travel_min_rad = trim + 0.2;  // the range starts 0.2 rad above trim
  ctx.limits.channel[0].travel_max_rad = trim + 0.5;
  LmpcConfig cfg;
  cfg.time_budget_ms = 0.0;
  LmpcController c(ctx, cfg);
  const double step = 10.0 * ctx.model.T;
  const ControlOutput o = c.step(input(0, Eigen::Vector4d::Zero()));
  EXPECT_EQ(o.status, ControllerStatus::kInfeasible);
  EXPECT_NEAR(o.u[0], trim + step, 1e-12);
  // 0.2 rad at 0.08 rad per step: steps 0, 1 infeasible, then the range is reachable.
  EXPECT_EQ(c.step(input(1, Eigen::Vector4d::Zero())).status, ControllerStatus::kInfeasible);
  const ControlOutput third = c.step(input(2, Eigen::Vector4d::Zero()));
  EXPECT_NE(third.status, ControllerStatus::kInfeasible);
  EXPECT_GE(third.u[0], ctx.limits.channel[0].travel_min_rad - 1e-12);
}

// Over budget: the previous plan shifted, clipped to the bounds, status timeout. The window the
// mpc service passes (time_left_ms) makes the budget unmeetable in the second step.
TEST(LmpcController, TimeoutAppliesTheShiftedPlanWithinTheBounds) {
  const auto s = scv::hil::loadScenario(stepScenario(), kLimitsOn);
  const ControllerContext ctx = scv::hil::controllerContext(s);
  LmpcController c(ctx, LmpcConfig{.time_budget_ms = 1000.0});
  const ControlOutput first = c.step(input(0, Eigen::Vector4d::Zero()));
  ASSERT_EQ(first.status, ControllerStatus::kNotReady);  // solved; the history is still padded
  const Eigen::VectorXd plan = c.lastResult().z;
  ControlInput late = input(1, Eigen::Vector4d::Zero());
  late.time_left_ms = 1e-9;
  const ControlOutput o = c.step(late);
  EXPECT_EQ(o.status, ControllerStatus::kTimeout);
  const double step = 10.0 * ctx.model.T;
  for (int ch = 0; ch < 2; ++ch) {
    const double want = std::clamp(ctx.model.u_trim[ch] + plan[2 + ch], first.u[ch] - step, first.u[ch] + step);
    EXPECT_NEAR(o.u[ch], std::clamp(want, -0.5, 0.5), 1e-12) << "channel " << ch;
  }
  // Without any plan (first step over budget) the fallback is trim.
  LmpcController t(ctx, LmpcConfig{.time_budget_ms = 1e-9});
  const ControlOutput o0 = t.step(input(0, Eigen::Vector4d::Zero()));
  EXPECT_EQ(o0.status, ControllerStatus::kTimeout);
  EXPECT_TRUE(o0.u.isApprox(ctx.model.u_trim));
}

TEST(LmpcController, NonFiniteStateHoldsTheLastCommand) {
  const auto s = scv::hil::loadScenario(stepScenario(), kLimitsOn);
  LmpcController c(scv::hil::controllerContext(s), LmpcConfig{.time_budget_ms = 0.0});
  const ControlOutput a = c.step(input(0, Eigen::Vector4d::Zero()));
  Eigen::Vector4d bad = Eigen::Vector4d::Zero();
  bad[1] = std::nan("");
  const ControlOutput b = c.step(input(1, bad));
  EXPECT_EQ(b.status, ControllerStatus::kInvalidInput);
  EXPECT_EQ(b.u, a.u);
}

// The iteration cap is a solve failure: the shifted plan (trim at the first step), clipped to the
// bounds, status fallback.
TEST(LmpcController, IterationCapFallsBackWithinTheBounds) {
  const auto s = scv::hil::loadScenario(stepScenario(), kLimitsOn);
  const ControllerContext ctx = scv::hil::controllerContext(s);
  LmpcController c(ctx, LmpcConfig{.time_budget_ms = 0.0, .max_iterations = 1});
  Eigen::Vector2d prev = ctx.model.u_trim;
  for (long k = 0; k < 5; ++k) {
    const ControlOutput o = c.step(input(k, Eigen::Vector4d::Zero()));
    EXPECT_EQ(o.status, ControllerStatus::kFallback) << "step " << k;
    EXPECT_LE(o.u.cwiseAbs().maxCoeff(), 0.5);
    EXPECT_LE((o.u - prev).cwiseAbs().maxCoeff(), 10.0 * ctx.model.T + 1e-12);
    prev = o.u;
  }
}

// With every limit off (the paper scenario's actuators) the QP has no rows: one Newton step, the
// unconstrained optimum -H^-1 g.
TEST(LmpcController, WithoutLimitsTheQpIsUnconstrained) {
  const auto s = scv::hil::loadScenario(stepScenario(), {"mpc.controller=lmpc"});
  LmpcController c(scv::hil::controllerContext(s), LmpcConfig{.time_budget_ms = 0.0});
  (void)c.step(input(0, Eigen::Vector4d::Zero()));
  const qp::Problem& p = c.lastProblem();
  EXPECT_TRUE(p.D.empty());
  EXPECT_TRUE(qp::rows(p).a.empty());
  EXPECT_EQ(c.lastResult().iterations, 1);
  const Eigen::VectorXd z = p.H.ldlt().solve(-p.g);
  EXPECT_LT((c.lastResult().z - z).lpNorm<Eigen::Infinity>(), 1e-10);
}
