// The frozen-parameter plant (model.plant: frozen-lpv, the paper's Fig. 5): its right-hand side is
// the LPV form at the frozen pi, its reported planing force is the term it integrates, and its keys
// are validated like every other vehicle key.
#include <gtest/gtest.h>

#include "../common/test_util.hpp"
#include "scv/common/config.hpp"
#include "scv/model/dynamics.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

using namespace scv::model;
using scv::common::ConfigError;

namespace {
VehicleParams frozen(double pi1, double pi3, ModelVariant variant = ModelVariant::kCorrected) {
  VehicleParams p;
  p.variant = variant;
  p.plant = PlantModel::kFrozenLpv;
  p.frozen_pi1 = pi1;
  p.frozen_pi3 = pi3;
  return p;
}
}  // namespace

// Exact (bitwise) equality: the plant must evaluate the very expression the controllers' model is
// built from, A(pi) x + Ad(pi) x_tau + B u + G, whether or not the transom touches the wall.
TEST(FrozenLpvPlant, RhsEqualsTheLpvFormAtTheFrozenParametersExactly) {
  const std::vector<std::pair<double, double>> pis = {{865.625, 1416.35}, {0.0, 0.0}, {300.0, 120.0}};
  for (ModelVariant variant : {ModelVariant::kCorrected, ModelVariant::kAsPrinted}) {
    for (const auto& [pi1, pi3] : pis) {
      const VehicleParams p = frozen(pi1, pi3, variant);
      const VehicleDynamics dyn(p);
      const LpvModel m = buildLpvModel(p);
      for (int t = 0; t < 100; ++t) {
        const Vec4 x = Vec4::Random() * 0.2, xd = Vec4::Random() * 0.2;
        const Vec2 u = Vec2::Random() * 0.1;
        const Vec4 expected = m.A(pi1, pi3) * x + m.Ad(pi1, pi3) * xd + m.B * u + m.G;
        const Vec4 f = dyn.rhs(x, xd, u);
        for (int i = 0; i < 4; ++i) ASSERT_EQ(f(i), expected(i)) << "pi = (" << pi1 << ", " << pi3 << ") row " << i;
      }
    }
  }
}

// Frozen at the pi a contact state actually has, the frozen plant must reproduce the nonlinear
// plant there (same force, same derivative): an independent check of the force it reports.
TEST(FrozenLpvPlant, AtTheStatesOwnPiItMatchesTheNonlinearPlant) {
  const VehicleParams nominal;
  const VehicleDynamics nonlinear(nominal);
  const double clearance = nonlinear.cavity().Rc - nominal.R;
  int checked = 0;
  for (int t = 0; t < 50; ++t) {
    Vec4 x = Vec4::Random(), xd = Vec4::Random();
    x(2) *= 0.05;
    xd(2) *= 0.05;
    const double gamma3 = (t % 2 ? 1.0 : -1.0) * (clearance + 0.001 + 0.05 * t / 49.0);
    xd(0) = x(0) + nominal.L * x(2) - gamma3;
    const Vec2 u = Vec2::Random() * 0.1;
    PlaningState ps;
    const Vec4 f_nl = nonlinear.rhs(x, xd, u, &ps);
    ASSERT_NE(ps.contact, Contact::kInside);
    const VehicleDynamics fz(frozen(ps.pi1, ps.pi3));
    PlaningState pf;
    const Vec4 f_fz = fz.rhs(x, xd, u, &pf);
    // Same quantities through different arithmetic: round-off of the largest term (~1e3 * |x|).
    EXPECT_LT((f_fz - f_nl).cwiseAbs().maxCoeff(), 1e-10 * (1 + 1e3 * (x.norm() + xd.norm())));
    EXPECT_NEAR(pf.force_N, ps.force_N, 1e-9 * (1 + std::abs(ps.force_N)));
    EXPECT_EQ(pf.contact, ps.contact);
    EXPECT_EQ(pf.pi1, ps.pi1);
    ++checked;
  }
  EXPECT_EQ(checked, 50);
}

// Inside the cavity the nonlinear plant has no planing force, the frozen one still has its
// (linear) term; with the trim input and a constant depth the LPV form is at equilibrium
// (A(:,1) + Ad(:,1) = 0, B u* + G = 0), so the frozen plant holds any depth.
TEST(FrozenLpvPlant, HoldsAConstantDepthAtTrimAndReportsItsPlaningTerm) {
  const VehicleParams p = frozen(865.625, 1416.35);
  const Vec2 u = trimInput(buildLpvModel(p));
  VehiclePlant plant(p, Vec4(0.5, 0.0, 0.0, 0.0));
  for (int i = 0; i < 2000; ++i) plant.step(u);  // 1 s
  EXPECT_NEAR(plant.state()(0), 0.5, 1e-9);
  EXPECT_NEAR(plant.state().tail<3>().norm(), 0.0, 1e-9);
  EXPECT_EQ(plant.lastPlaning().pi1, 865.625);
  EXPECT_EQ(plant.lastPlaning().pi3, 1416.35);
  EXPECT_NEAR(plant.lastPlaning().force_N, 0.0, 1e-6);

  // Off equilibrium (pitched up, inside the cavity): the nonlinear plant reports no force, the
  // frozen plant the LPV term -pi1 (theta - theta_tau + w_tau/V) - pi3 gamma3, times pi rho m R^2 L.
  const Vec4 x(0.0, 0.0, 0.001, 0.0), xd = Vec4::Zero();
  const VehicleDynamics nl{VehicleParams{}}, fz(p);
  EXPECT_EQ(nl.planing(x, xd).force_N, 0.0);
  const double norm = M_PI * p.rho * p.m * p.R * p.R * p.L;
  const double expected = norm * (-865.625 * 0.001 - 1416.35 * (p.L * 0.001));
  EXPECT_NEAR(fz.planing(x, xd).force_N, expected, 1e-9 * std::abs(expected));
  EXPECT_EQ(fz.planing(x, xd).contact, Contact::kInside);
}

TEST(FrozenLpvPlant, ConfigKeysAreValidated) {
  const auto dir = scv::test::scratchDir();
  const auto ok =
      scv::test::writeFile(dir / "ok.yaml", "model:\n  plant: frozen-lpv\n  frozen_pi1: 865.625\n  frozen_pi3: 0\n");
  const VehicleParams p = loadVehicleParams(ok);
  EXPECT_EQ(p.plant, PlantModel::kFrozenLpv);
  EXPECT_EQ(p.frozen_pi1, 865.625);
  EXPECT_EQ(p.frozen_pi3, 0.0);
  EXPECT_STREQ(toString(p.plant), "frozen-lpv");
  EXPECT_EQ(loadVehicleParams(ok, {"model.frozen_pi3=12.5"}).frozen_pi3, 12.5);
  EXPECT_EQ(VehicleParams{}.plant, PlantModel::kNonlinear);

  struct Case {
    std::string yaml, key;
    int line;
    std::string reason_part;
  };
  const std::vector<Case> cases = {
      {"model:\n  plant: frozen\n", "model.plant", 2, "one of: nonlinear, frozen-lpv"},
      {"model:\n  plant: frozen-lpv\n  frozen_pi3: 1\n", "model.frozen_pi1", 2,
       "required with model.plant: frozen-lpv"},
      {"model:\n  plant: frozen-lpv\n  frozen_pi1: 1\n", "model.frozen_pi3", 2, "required"},
      {"model:\n  plant: frozen-lpv\n  frozen_pi1: -1\n  frozen_pi3: 1\n", "model.frozen_pi1", 3, ">= 0"},
      {"model:\n  plant: frozen-lpv\n  frozen_pi1: 1\n  frozen_pi3: abc\n", "model.frozen_pi3", 4, "expected a number"},
      {"model:\n  frozen_pi1: 865.625\n", "model.frozen_pi1", 2, "only used with model.plant: frozen-lpv"},
      {"model:\n  plant: nonlinear\n  frozen_pi3: 1\n", "model.frozen_pi3", 3, "only used with"},
  };
  for (const auto& c : cases) {
    const auto path = scv::test::writeFile(dir / "bad.yaml", c.yaml);
    try {
      loadVehicleParams(path);
      ADD_FAILURE() << "accepted:\n" << c.yaml;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file, path) << e.what();
      EXPECT_EQ(e.key, c.key) << c.yaml << " -> " << e.what();
      EXPECT_EQ(e.line, c.line) << c.yaml << " -> " << e.what();
      EXPECT_NE(e.reason.find(c.reason_part), std::string::npos) << c.yaml << " -> " << e.what();
    }
  }
  // Programmatic parameter sets are checked too.
  VehicleParams bad = frozen(std::nan(""), 0.0);
  EXPECT_THROW(validateVehicleParams(bad), std::invalid_argument);
}
