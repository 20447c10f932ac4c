// config/vehicle.yaml loading and validation.
#include <gtest/gtest.h>

#include "../common/test_util.hpp"
#include "scv/common/config.hpp"
#include "scv/model/cavity.hpp"
#include "scv/model/params.hpp"
#include "test_numbers.hpp"

using namespace scv::model;
using scv::common::ConfigError;

namespace {
const std::string kRepoConfig = std::string(SCV_CONFIG_DIR) + "/vehicle.yaml";

ConfigError loadError(const std::string& yaml, std::vector<std::string> overrides = {}) {
  const auto dir = scv::test::scratchDir();
  const auto path = scv::test::writeFile(dir / "v.yaml", yaml);
  try {
    loadVehicleParams(path, overrides);
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.file == path || e.file == "--set", true) << e.what();
    return e;
  }
  ADD_FAILURE() << "accepted:\n" << yaml;
  return ConfigError("", "", -1, "");
}
}  // namespace

TEST(VehicleConfig, RepositoryConfigHasThePapersValues) {
  const VehicleParams p = loadVehicleParams(kRepoConfig);
  const VehicleParams d;
  EXPECT_EQ(p.g, 9.81);
  EXPECT_EQ(p.m, 2.0);
  EXPECT_EQ(p.n, 0.5);
  EXPECT_EQ(p.Rn, 0.0191);
  EXPECT_EQ(p.R, 0.0508);
  EXPECT_EQ(p.L, 1.8);
  EXPECT_EQ(p.V, 75.0);
  EXPECT_EQ(p.sigma, 0.03);
  EXPECT_EQ(p.Cx0, 0.82);
  EXPECT_EQ(p.rho, 1000.0);
  EXPECT_EQ(p.Rc_fixed, 0.0902);
  EXPECT_EQ(p.Rc_dot_fixed, -3.2965);
  EXPECT_EQ(p.cavity_model, CavityModel::kLogvinovich);
  EXPECT_EQ(p.variant, ModelVariant::kCorrected);
  EXPECT_EQ(p.pi1_max, 865.625);
  EXPECT_EQ(p.pi3_max, 1416.35);
  EXPECT_EQ(p.dt, 0.0005);
  EXPECT_EQ(p.radius_factor, d.radius_factor);
  EXPECT_EQ(p.source, kRepoConfig);
}

TEST(VehicleConfig, LogvinovichReproducesTable1) {
  const VehicleParams p = loadVehicleParams(kRepoConfig);
  const Cavity c = cavityAtTransom(p);
  // Table 1: 0.0902, -3.2965; notes: 0.0901755, -3.29655 (half-unit tolerances).
  EXPECT_TRUE(scv::test::matchesPrinted(c.Rc, "0.0902"));
  EXPECT_TRUE(scv::test::matchesPrinted(c.Rc_dot, "-3.2965"));
  EXPECT_TRUE(scv::test::matchesPrinted(c.Rc, "0.0901755"));
  EXPECT_TRUE(scv::test::matchesPrinted(c.Rc_dot, "-3.29655"));
  // Independent: dRc/dt is V times the slope of the cavity profile Rc(x) at x = L (the printed
  // dRc/dt formula is that derivative), checked by central differences in L.
  const double h = 1e-5;
  const double slope =
      (logvinovichCavity(p.Rn, p.L + h, p.V, p.sigma).Rc - logvinovichCavity(p.Rn, p.L - h, p.V, p.sigma).Rc) / (2 * h);
  EXPECT_NEAR(c.Rc_dot, p.V * slope, 1e-6);
  // Perturbation factors.
  VehicleParams q = p;
  q.radius_factor = 0.8;
  q.rate_factor = 1.1;
  EXPECT_NEAR(cavityAtTransom(q).Rc, 0.8 * c.Rc, 1e-15);
  EXPECT_NEAR(cavityAtTransom(q).Rc_dot, 1.1 * c.Rc_dot, 1e-14);
  q.cavity_model = CavityModel::kFixed;
  q.radius_factor = 1.0;
  q.rate_factor = 1.0;
  EXPECT_EQ(cavityAtTransom(q).Rc, 0.0902);
  EXPECT_EQ(cavityAtTransom(q).Rc_dot, -3.2965);
  EXPECT_THROW(logvinovichCavity(p.Rn, p.L, p.V, 0.7), std::invalid_argument);
  EXPECT_THROW(logvinovichCavity(p.Rn, 0.01, p.V, p.sigma), std::invalid_argument);  // K1 <= 0
  EXPECT_THROW(logvinovichCavity(p.Rn, 10.0, p.V, p.sigma), std::invalid_argument);  // cavity closed
}

TEST(VehicleConfig, EmptyFileGivesDefaultsAndOverridesApply) {
  const auto dir = scv::test::scratchDir();
  const auto path = scv::test::writeFile(dir / "v.yaml", "");
  const VehicleParams p = loadVehicleParams(
      path, {"vehicle.V=60", "model.variant=as-printed", "polytope.pi1=[0, 500]", "cavity.radius_factor=1.2"});
  EXPECT_EQ(p.V, 60.0);
  EXPECT_NEAR(p.tau(), 0.03, 1e-15);
  EXPECT_EQ(p.variant, ModelVariant::kAsPrinted);
  EXPECT_EQ(p.pi1_max, 500.0);
  EXPECT_EQ(p.radius_factor, 1.2);
  EXPECT_EQ(p.L, 1.8);
}

TEST(VehicleConfig, BadValuesNameFileKeyLineAndReason) {
  struct Case {
    std::string yaml;
    std::string key;
    int line;
    std::string reason_part;
  };
  const std::vector<Case> cases = {
      {"vehicle:\n  L: -1.8\n", "vehicle.L", 2, "> 0"},
      {"vehicle:\n  V: 0\n", "vehicle.V", 2, "> 0"},
      {"vehicle:\n  R: abc\n", "vehicle.R", 2, "expected a number"},
      {"vehicle:\n  g: 9.81\n  sigma: 1.0\n", "vehicle.sigma", 3, "(0, 1)"},
      {"vehicle:\n  sigma: 0\n", "vehicle.sigma", 2, "(0, 1)"},
      {"vehicle:\n  sigma: 0.7\n", "vehicle.sigma", 2, "1.92/sigma"},
      {"vehicle:\n  Rn: 0.06\n", "vehicle.Rn", 2, "must be < vehicle radius"},
      {"vehicle:\n  n: 1.5\n", "vehicle.n", 2, "(0, 1]"},
      {"vehicle:\n  Lenght: 1.8\n", "vehicle.Lenght", 2, "unknown key"},
      {"vehicle:\n  L: 1.8\nvehicel:\n  V: 75\n", "vehicel", 3, "unknown key"},
      {"cavity:\n  radius_factor: 0.5\n", "cavity.radius_factor", 2, "must be > R"},
      {"cavity:\n  model: fixed\n  Rc: 0.05\n", "cavity.Rc", 3, "must be > R"},
      {"cavity:\n  model: fixed\n  Rc_dot: 1.0\n", "cavity.Rc_dot", 3, "must be < 0"},
      {"cavity:\n  model: guess\n", "cavity.model", 2, "one of: logvinovich, fixed"},
      {"model:\n  variant: printed\n", "model.variant", 2, "one of: corrected, as-printed"},
      {"polytope:\n  pi1: [900, 0]\n", "polytope.pi1", 2, "lower bound"},
      {"polytope:\n  pi3: [-1, 10]\n", "polytope.pi3", 2, ">= 0"},
      {"polytope:\n  pi1: [0, 1, 2]\n", "polytope.pi1", 2, "expected 2 numbers"},
      {"integrator:\n  dt: 0.03\n", "integrator.dt", 2, "<= the delay tau"},
      {"integrator:\n  dt: -1\n", "integrator.dt", 2, "> 0"},
      {"integrator:\n  dt: 1e-12\n", "integrator.dt", 2, "is too small"},
      {"integrator: 5\n", "integrator", 1, "expected a map"},
  };
  for (const auto& c : cases) {
    const ConfigError e = loadError(c.yaml);
    EXPECT_EQ(e.key, c.key) << c.yaml << " -> " << e.what();
    EXPECT_EQ(e.line, c.line) << c.yaml << " -> " << e.what();
    EXPECT_NE(e.reason.find(c.reason_part), std::string::npos) << c.yaml << " -> " << e.what();
  }
}

TEST(VehicleConfig, BadOverridesAndFiles) {
  auto e = loadError("vehicle:\n  V: 75\n", {"vehicle.V"});
  EXPECT_EQ(e.file, "--set");
  e = loadError("vehicle:\n  V: 75\n", {"vehicle.V=-3"});
  EXPECT_EQ(e.key, "vehicle.V");
  EXPECT_EQ(e.line, 0);  // set on the command line
  e = loadError("vehicle:\n  V: 75\n", {"vehicle.speed=3"});
  EXPECT_EQ(e.key, "vehicle.speed");
  EXPECT_EQ(e.reason, "unknown key");
  e = loadError("vehicle: [1, 2\n");
  EXPECT_GE(e.line, 1);
  EXPECT_THROW(loadVehicleParams("/nonexistent/vehicle.yaml"), ConfigError);
}

TEST(VehicleConfig, ProgrammaticValidation) {
  VehicleParams p;
  EXPECT_NO_THROW(validateVehicleParams(p));
  p.radius_factor = 0.5;
  EXPECT_THROW(validateVehicleParams(p), std::invalid_argument);
  p = VehicleParams{};
  p.V = -1;
  EXPECT_THROW(validateVehicleParams(p), std::invalid_argument);
  p = VehicleParams{};
  p.sigma = 1.0;
  EXPECT_THROW(validateVehicleParams(p), std::invalid_argument);
}
