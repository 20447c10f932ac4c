#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <limits>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"

using Eigen::MatrixXd;
using Eigen::Vector2d;
using Eigen::Vector4d;
using scv::control::BaselineConfig;
using scv::control::BaselineController;
using scv::control::ControlInput;
using scv::control::ControllerContext;
using scv::control::ControllerStatus;

namespace {
// The real design pipeline: Table-1 parameters -> LPV model -> ZOH at T = 8 ms (d = 3).
ControllerContext paperContext() {
  const scv::model::VehicleParams p;
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008, "zoh");
  ctx.V = p.V;
  return ctx;
}
double spectralRadius(const MatrixXd& M) {
  const Eigen::VectorXcd ev = M.eigenvalues();
  double r = 0;
  for (int i = 0; i < ev.size(); ++i) r = std::max(r, std::abs(ev[i]));
  return r;
}
ControlInput input(long k, const Vector4d& x, const Vector4d& r = Vector4d::Zero()) {
  ControlInput in;
  in.step = k;
  in.t = 0.008 * k;
  in.x = x;
  in.x_ref = r;
  return in;
}
}  // namespace

TEST(Baseline, AugmentedModelHasTheDelayLineStructure) {
  const ControllerContext ctx = paperContext();
  ASSERT_EQ(ctx.model.d, 3);
  MatrixXd Aa, Ba;
  scv::control::delayAugmentedModel(ctx.model, 3, Aa, Ba);
  ASSERT_EQ(Aa.rows(), 16);
  EXPECT_TRUE(Aa.block(0, 0, 4, 4).isApprox(MatrixXd(ctx.model.A[3])));
  EXPECT_TRUE(Aa.block(0, 12, 4, 4).isApprox(MatrixXd(ctx.model.Ad[3])));
  EXPECT_TRUE(Aa.block(4, 0, 4, 4).isIdentity());
  EXPECT_TRUE(Aa.block(8, 4, 4, 4).isIdentity());
  EXPECT_TRUE(Aa.block(12, 8, 4, 4).isIdentity());
  EXPECT_EQ(Aa.bottomRows(12).cwiseAbs().sum(), 12.0);  // nothing but the three shift identities
  EXPECT_TRUE(Ba.topRows(4).isApprox(MatrixXd(ctx.model.B_vertex.empty() ? ctx.model.B : ctx.model.B_vertex[3])));
  EXPECT_EQ(Ba.bottomRows(12).cwiseAbs().sum(), 0.0);
  // Simulating the augmented system equals stepping the delay equation directly.
  std::vector<Vector4d> xs = {Vector4d(0.1, 0.2, -0.01, 0.3), Vector4d(0.0, -0.1, 0.02, 0.1),
                              Vector4d(0.05, 0.0, 0.0, -0.2), Vector4d(0.02, 0.1, 0.01, 0.0)};  // x(k-3..k)
  const Vector2d du(0.01, -0.02);
  Eigen::VectorXd X(16);
  for (int i = 0; i <= 3; ++i) X.segment<4>(4 * i) = xs[3 - i];  // [x(k); x(k-1); x(k-2); x(k-3)]
  const Eigen::VectorXd Xn = Aa * X + Ba * du;
  const auto& B = ctx.model.B_vertex.empty() ? ctx.model.B : ctx.model.B_vertex[3];
  const Vector4d direct = ctx.model.A[3] * xs[3] + ctx.model.Ad[3] * xs[0] + B * du;
  EXPECT_LT((Xn.head<4>() - direct).norm(), 1e-12 * (1 + direct.norm()));
  EXPECT_EQ(Xn.segment<4>(4), xs[3]);
}

TEST(Baseline, NominalDesignIsSchurStableAndConverged) {
  const ControllerContext ctx = paperContext();
  const BaselineController c(ctx);
  EXPECT_EQ(c.designVertex(), 0);  // the (pi1, pi3) = (0, 0) vertex
  EXPECT_EQ(ctx.model.vertices[c.designVertex()].pi1, 0.0);
  EXPECT_LT(c.riccati().residual, 1e-8);
  // The open loop is unstable (continuous eigenvalues 4.73 +/- 30.8j -> |e^{sT}| = 1.039) and the
  // closed loop of the augmented model is Schur stable.
  EXPECT_GT(spectralRadius(c.augmentedA()), 1.03);
  const double rho = spectralRadius(c.augmentedA() - c.augmentedB() * c.gain());
  EXPECT_LT(rho, 1.0);
  // Inside the cavity Ad = 0: the optimal gain puts no weight on the delayed states.
  EXPECT_LT(c.gain().rightCols(12).cwiseAbs().maxCoeff(), 1e-9 * c.gain().cwiseAbs().maxCoeff());
}

TEST(Baseline, DesignAtAContactVertexUsesTheDelayedStates) {
  const ControllerContext ctx = paperContext();
  BaselineConfig cfg;
  cfg.design_vertex = 1;  // (pi1_max, pi3_min): planing on the delayed states
  const BaselineController c(ctx, cfg);
  ASSERT_GT(ctx.model.vertices[1].pi1, 0.0);
  EXPECT_LT(spectralRadius(c.augmentedA() - c.augmentedB() * c.gain()), 1.0);
  EXPECT_GT(c.gain().rightCols(4).cwiseAbs().maxCoeff(), 1e-3 * c.gain().leftCols(4).cwiseAbs().maxCoeff());
}

TEST(Baseline, AtTheReferenceTheCommandIsTrim) {
  const ControllerContext ctx = paperContext();
  BaselineController c(ctx);
  const Vector4d x(0.7, 0, 0, 0);  // any constant depth is an equilibrium with u_trim
  for (long k = 0; k < 6; ++k) {
    const auto out = c.step(input(k, x, x));
    EXPECT_LT((out.u - ctx.model.u_trim).norm(), 1e-15);
    EXPECT_EQ(out.status, k < 3 ? ControllerStatus::kNotReady : ControllerStatus::kOk) << k;
  }
}

TEST(Baseline, CommandIsTrimMinusGainTimesAugmentedError) {
  const ControllerContext ctx = paperContext();
  BaselineController c(ctx);
  const std::vector<Vector4d> xs = {Vector4d(0.0, 0.1, 0.001, 0.0), Vector4d(0.01, 0.2, 0.002, -0.1),
                                    Vector4d(0.02, 0.0, -0.001, 0.05), Vector4d(0.05, -0.1, 0.0, 0.02),
                                    Vector4d(0.08, 0.1, 0.003, 0.0)};
  const Vector4d r(1.0, 0, 0, 0);
  Vector2d u;
  for (std::size_t k = 0; k < xs.size(); ++k) u = c.step(input(static_cast<long>(k), xs[k], r)).u;
  Eigen::VectorXd e(16);
  for (int i = 0; i <= 3; ++i) e.segment<4>(4 * i) = xs[4 - i] - r;
  EXPECT_LT((u - (ctx.model.u_trim - c.gain() * e)).norm(), 1e-12);
}

TEST(Baseline, NonFiniteInputHoldsTheLastCommand) {
  const ControllerContext ctx = paperContext();
  BaselineController c(ctx);
  // Before any valid state: trim.
  auto out = c.step(input(0, Vector4d(NAN, 0, 0, 0)));
  EXPECT_EQ(out.status, ControllerStatus::kInvalidInput);
  EXPECT_EQ(out.u, ctx.model.u_trim);
  const auto good = c.step(input(1, Vector4d(0.0, 0.1, 0.0, 0.0), Vector4d(1, 0, 0, 0)));
  for (const Vector4d& bad : {Vector4d(0, std::numeric_limits<double>::infinity(), 0, 0), Vector4d(0, 0, 0, NAN)}) {
    out = c.step(input(2, bad, Vector4d(1, 0, 0, 0)));
    EXPECT_EQ(out.status, ControllerStatus::kInvalidInput);
    EXPECT_EQ(out.u, good.u);
  }
  out = c.step(input(3, Vector4d::Zero(), Vector4d(NAN, 0, 0, 0)));  // a NaN reference too
  EXPECT_EQ(out.status, ControllerStatus::kInvalidInput);
  // A state so large that the command overflows is rejected, never returned.
  out = c.step(input(4, Vector4d(1e308, -1e308, 1e308, -1e308)));
  EXPECT_TRUE(out.u.allFinite());
  // Valid input resumes control.
  out = c.step(input(5, Vector4d(1, 0, 0, 0), Vector4d(1, 0, 0, 0)));
  EXPECT_TRUE(out.u.allFinite());
  EXPECT_NE(out.status, ControllerStatus::kInvalidInput);
}

TEST(Baseline, ResetForgetsTheHistory) {
  const ControllerContext ctx = paperContext();
  BaselineController a(ctx), b(ctx);
  for (long k = 0; k < 5; ++k) a.step(input(k, Vector4d(0.1 * k, 0, 0, 0)));
  a.reset();
  for (long k = 0; k < 4; ++k) {
    const Vector4d x(0.01 * k, 0.1, 0, 0);
    const auto oa = a.step(input(k, x)), ob = b.step(input(k, x));
    EXPECT_EQ(oa.u, ob.u);
    EXPECT_EQ(oa.status, ob.status);
  }
}

TEST(Baseline, ConfigIsValidatedWithKeyAndLine) {
  const YAML::Node mpc =
      YAML::Load("controller: baseline\nbaseline:\n  q_weights: [10, 0.1, 1, 0.01]\n  r_weights: [1, 2]\n");
  const BaselineConfig cfg = scv::control::parseBaselineConfig(mpc, "s.yaml");
  EXPECT_EQ(cfg.q_weights, Vector4d(10, 0.1, 1, 0.01));
  EXPECT_EQ(cfg.r_weights, Vector2d(1, 2));
  EXPECT_EQ(scv::control::parseBaselineConfig(YAML::Load("controller: baseline"), "s.yaml").q_weights,
            BaselineConfig{}.q_weights);
  try {
    scv::control::parseBaselineConfig(YAML::Load("baseline:\n  q_weights: [0, 1, 1, 1]\n"), "s.yaml");
    FAIL();
  } catch (const scv::common::ConfigError& e) {
    EXPECT_EQ(e.key, "mpc.baseline.q_weights");
    EXPECT_EQ(e.line, 2);
    EXPECT_EQ(e.file, "s.yaml");
  }
  EXPECT_THROW(scv::control::parseBaselineConfig(YAML::Load("baseline: {gain: 3}"), "s.yaml"),
               scv::common::ConfigError);
  BaselineConfig bad;
  bad.design_vertex = 17;
  EXPECT_THROW(BaselineController(paperContext(), bad), std::invalid_argument);
}
