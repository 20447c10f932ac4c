// VehiclePlant: trim, history, fault-injection setters.
#include <gtest/gtest.h>

#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

using namespace scv::model;

TEST(VehiclePlant, TrimHoldsDepthForOneSecond) {
  VehicleParams p;
  const Vec2 u = trimInput(buildLpvModel(p));
  for (double z0 : {0.0, 0.5}) {
    // Any constant depth is an equilibrium (A(:,1) + Ad(:,1) = 0); the vehicle cruised at z0 before t = 0.
    VehiclePlant plant(p, Vec4(z0, 0, 0, 0));
    double worst = 0;
    for (int k = 0; k < 2000; ++k) {
      plant.step(u);
      worst = std::max(worst, (plant.state() - Vec4(z0, 0, 0, 0)).cwiseAbs().maxCoeff());
      ASSERT_EQ(plant.lastPlaning().contact, Contact::kInside);
    }
    EXPECT_NEAR(plant.time(), 1.0, 1e-12);
    // Round-off of B u* + G (~1e-15) amplified by the unstable pair (e^{4.7 t}) stays tiny.
    EXPECT_LT(worst, 1e-9) << "z0 = " << z0;
  }
  // Without trim, gravity pulls the vehicle down within the same second.
  VehiclePlant untrimmed(p);
  for (int k = 0; k < 2000; ++k) untrimmed.step(Vec2::Zero());
  EXPECT_GT(std::abs(untrimmed.state()(0)), 0.1);
}

TEST(VehiclePlant, ReportsPlaningOfCurrentAndDelayedState) {
  VehicleParams p;
  VehiclePlant plant(p);
  const Vec2 u = trimInput(buildLpvModel(p)) + Vec2(0.02, 0.0);
  bool contact = false;
  for (int k = 0; k < 1000 && !contact; ++k) {
    plant.step(u);
    const PlaningState ref = planingForce(plant.dynamics().geometry(), plant.state(), plant.delayedState());
    EXPECT_EQ(plant.lastPlaning().force_N, ref.force_N);
    EXPECT_EQ(plant.lastPlaning().contact, ref.contact);
    contact = ref.contact != Contact::kInside;
  }
  EXPECT_TRUE(contact) << "a fin offset should drive the tail into the cavity wall within 0.5 s";
  EXPECT_NE(plant.lastPlaning().force_N, 0.0);
  EXPECT_GT(plant.lastPlaning().pi1, 0.0);
  // The delayed state is the state tau ago (tau = 48 steps: exact grid point).
  VehiclePlant probe(p);
  std::vector<Vec4> xs{probe.state()};
  for (int k = 0; k < 100; ++k) xs.push_back(probe.step(u));
  EXPECT_LT((probe.delayedState() - xs[100 - 48]).norm(), 1e-12);
}

TEST(VehiclePlant, SpeedChangeMovesTheDelay) {
  VehicleParams p;
  VehiclePlant plant(p);
  EXPECT_NEAR(plant.tau(), 0.024, 1e-15);
  plant.setSpeed(60.0);
  EXPECT_NEAR(plant.tau(), 0.03, 1e-15);
  EXPECT_EQ(plant.params().V, 60.0);
  EXPECT_THROW(plant.setSpeed(0.0), std::invalid_argument);
  EXPECT_THROW(plant.setSpeed(1.0), std::invalid_argument);      // tau 1.8 s > 1 s of history
  EXPECT_THROW(plant.setSpeed(10000.0), std::invalid_argument);  // tau < dt
  EXPECT_EQ(plant.params().V, 60.0);
  EXPECT_NEAR(plant.tau(), 0.03, 1e-15);
  const Vec2 u = trimInput(buildLpvModel(plant.params()));
  for (int k = 0; k < 200; ++k) plant.step(u);
  EXPECT_LT(plant.state().norm(), 1e-9);  // still trimmed: u* does not depend on V... through G only
}

TEST(VehiclePlant, RadiusFactorAndExternalLoad) {
  VehicleParams p;
  VehiclePlant plant(p);
  const double Rc = plant.dynamics().cavity().Rc;
  plant.setRadiusFactor(1.2);
  EXPECT_NEAR(plant.dynamics().cavity().Rc, 1.2 * Rc, 1e-15);
  EXPECT_THROW(plant.setRadiusFactor(0.5), std::invalid_argument);  // Rc < R
  EXPECT_NEAR(plant.dynamics().cavity().Rc, 1.2 * Rc, 1e-15);       // unchanged
  const Vec2 u = trimInput(buildLpvModel(p));
  plant.setExternalLoad(ExternalLoad{50.0, -1.0, 0.0});
  for (int k = 0; k < 20; ++k) plant.step(u);
  // 10 ms of a 50 N push at the centre of mass: w ~ a t, a = F / m_b.
  const double mb = 7.0 / 9.0 * M_PI * p.rho * p.m * p.R * p.R * p.L;
  EXPECT_NEAR(plant.state()(1) + 17.0 * p.L / 28.0 * plant.state()(3), 50.0 / mb * 0.01, 0.05 * 50.0 / mb * 0.01);
  EXPECT_THROW(plant.step(Vec2(NAN, 0)), std::invalid_argument);
}

TEST(VehiclePlant, IntegratorStepConvergesOnTheVehicle) {
  // Self-convergence of the full plant in contact over 0.2 s (steps 1, 0.5, 0.25 ms vs 1/32 ms):
  // errors fall by clearly more than the 2nd-order factor 4 per halving.
  const auto run = [](double dt) {
    VehicleParams p;
    p.dt = dt;
    VehiclePlant plant(p);
    const Vec2 u = trimInput(buildLpvModel(p)) + Vec2(0.03, 0.0);
    const long n = std::lround(0.2 / dt);
    for (long k = 0; k < n; ++k) plant.step(u);
    return plant.state();
  };
  const Vec4 ref = run(0.00003125);
  const double e1 = (run(0.001) - ref).norm(), e2 = (run(0.0005) - ref).norm(), e3 = (run(0.00025) - ref).norm();
  EXPECT_GT(e1 / e2, 6.0);
  EXPECT_GT(e2 / e3, 6.0);
  EXPECT_LT(e2, 1e-6 * (1 + ref.norm()));
}
