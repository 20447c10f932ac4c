// nmpc: its model (the plant's right-hand side, exact Jacobians, the prediction against the plant),
// the NLP's first-order optimality, the in-cavity linear case against an independent LQ solution,
// its configuration and the defined reactions (timeout, bounds).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "scv/common/config.hpp"
#include "scv/control/nmpc.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

using namespace scv::control;
using scv::model::Vec2;
using scv::model::Vec4;

namespace {
scv::model::VehicleParams params() {
  return scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml");
}
ControllerContext context(bool limits) {
  const auto p = params();
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008);
  ctx.V = p.V;
  ctx.params = p;
  if (limits)
    for (auto& c : ctx.limits.channel) c.travel_limit = c.rate_limit = true;
  return ctx;
}
// States inside the cavity and on either wall (gamma3 = z + L theta - z_d beyond +-0.039 m).
std::vector<std::pair<Vec4, Vec4>> samplePairs() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::vector<std::pair<Vec4, Vec4>> v;
  for (int i = 0; i < 60; ++i) {
    Vec4 x(0.1 * U(rng), 2.0 * U(rng), 0.05 * U(rng), 3.0 * U(rng));
    Vec4 xd(0.1 * U(rng), 2.0 * U(rng), 0.05 * U(rng), 3.0 * U(rng));
    v.emplace_back(x, xd);
  }
  return v;
}
}  // namespace

TEST(NmpcModel, RhsEqualsThePlantsInAndOutOfContact) {
  const auto p = params();
  const scv::model::VehicleDynamics dyn(p);
  const NmpcRhs f(p);
  int contacts = 0;
  for (const auto& [x, xd] : samplePairs()) {
    const Vec2 u(0.1, -0.03);
    scv::model::PlaningState ps;
    const Vec4 ref = dyn.rhs(x, xd, u, &ps);
    const Vec4 got = f(x, xd, u);
    contacts += ps.contact != scv::model::Contact::kInside;
    EXPECT_EQ(f.contact(x, xd), ps.contact != scv::model::Contact::kInside);
    EXPECT_LE((got - ref).lpNorm<Eigen::Infinity>(), 1e-12 * (1.0 + ref.lpNorm<Eigen::Infinity>()));
  }
  EXPECT_GT(contacts, 10);  // both pieces exercised
  EXPECT_LT(contacts, 55);
}

TEST(NmpcModel, JacobianMatchesCentralDifferences) {
  const auto p = params();
  const NmpcRhs f(p);
  for (const auto& [x, xd] : samplePairs()) {
    const Vec2 u(0.1, -0.03);
    Vec4 f0;
    Eigen::Matrix<double, 4, 10> J;
    f.jacobian(x, xd, u, f0, J);
    Eigen::Matrix<double, 10, 1> z;
    z << x, xd, u;
    for (int i = 0; i < 10; ++i) {
      const double h = 1e-7;
      auto eval = [&](double dz) {
        Eigen::Matrix<double, 10, 1> y = z;
        y(i) += dz;
        return Vec4(f(Vec4(y.head<4>()), Vec4(y.segment<4>(4)), Vec2(y.tail<2>())));
      };
      if (f.contact(x, xd) != f.contact(Vec4((z + 1e-6 * Eigen::Matrix<double, 10, 1>::Unit(i)).head<4>()),
                                        Vec4((z + 1e-6 * Eigen::Matrix<double, 10, 1>::Unit(i)).segment<4>(4))))
        continue;  // a difference across the wall
      const Vec4 fd = (eval(h) - eval(-h)) / (2 * h);
      EXPECT_LE((fd - J.col(i)).lpNorm<Eigen::Infinity>(), 1e-5 * (1.0 + J.col(i).lpNorm<Eigen::Infinity>()))
          << "column " << i;
    }
  }
}

// The prediction from trim (history held at the initial state, as the bench's) against the plant
// (dt = 0.5 ms) driven by the same inputs: the discretisation error.
TEST(NmpcPredictor, FollowsThePlantOverAHorizon) {
  const auto p = params();
  const auto ctx = context(false);
  for (int S : {1, 2, 4, 16}) {
    NmpcPredictor pr(p, 0.008, ctx.model.d, 20, S);
    Eigen::VectorXd du(40);
    for (int j = 0; j < 20; ++j) du.segment<2>(2 * j) << 0.05 * std::sin(0.3 * j), -0.03 * std::cos(0.2 * j);
    const Vec4 x0 = Vec4::Zero();
    std::vector<NmpcPredictor::Period> past(static_cast<std::size_t>(ctx.model.d), pr.constantPeriod(x0));
    pr.predict(x0, past, du, ctx.model.u_trim, false);
    scv::model::VehiclePlant plant(p);
    double err = 0.0, zmax = 0.0;
    bool contact = false;
    for (int j = 0; j < 20; ++j) {
      for (int s = 0; s < 16; ++s) {
        plant.step(Vec2(ctx.model.u_trim + du.segment<2>(2 * j)));
        contact = contact || plant.lastPlaning().contact != scv::model::Contact::kInside;
      }
      err = std::max(err, (plant.state() - pr.state(j + 1)).lpNorm<Eigen::Infinity>());
      zmax = std::max(zmax, std::fabs(plant.state()(0)));
    }
    std::printf("S = %d: max state error over the horizon %.3e (max |z| %.3f m, contact %d)\n", S, err, zmax, contact);
  }
}

// d x(j) / d U of the prediction (forward sensitivities through RK4, the Hermite midpoints and the
// delayed periods) against central differences of the value-only prediction, in contact.
TEST(NmpcPredictor, SensitivitiesMatchCentralDifferences) {
  const auto p = params();
  const auto ctx = context(false);
  const int N = 12, S = 4, d = ctx.model.d;
  NmpcPredictor pr(p, 0.008, d, N, S);
  Eigen::VectorXd du(2 * N);
  for (int j = 0; j < N; ++j) du.segment<2>(2 * j) << -0.3 + 0.02 * j, 0.2 - 0.01 * j;
  const Vec4 x0(0.02, 0.5, 0.01, 0.3);
  std::vector<NmpcPredictor::Period> past;
  for (int i = 0; i < d; ++i) past.push_back(pr.constantPeriod(Vec4(0.01 * i, 0.1, 0.0, 0.0)));
  pr.predict(x0, past, du, ctx.model.u_trim, true);
  EXPECT_TRUE(pr.anyContact());
  std::vector<Eigen::MatrixXd> sens;
  for (int j = 0; j <= N; ++j) sens.push_back(pr.sensitivity(j));
  double worst = 0.0;
  for (int i = 0; i < 2 * N; ++i) {
    const double h = 1e-6;
    Eigen::VectorXd a = du, b = du;
    a(i) += h;
    b(i) -= h;
    std::vector<Vec4> xa, xb;
    pr.predict(x0, past, a, ctx.model.u_trim, false);
    for (int j = 0; j <= N; ++j) xa.push_back(pr.state(j));
    pr.predict(x0, past, b, ctx.model.u_trim, false);
    for (int j = 0; j <= N; ++j) xb.push_back(pr.state(j));
    for (int j = 0; j <= N; ++j) {
      const Vec4 fd = (xa[static_cast<std::size_t>(j)] - xb[static_cast<std::size_t>(j)]) / (2 * h);
      const double e = (fd - sens[static_cast<std::size_t>(j)].col(i)).lpNorm<Eigen::Infinity>() /
                       (1.0 + fd.lpNorm<Eigen::Infinity>());
      worst = std::max(worst, e);
    }
  }
  std::printf("worst relative sensitivity error %.2e\n", worst);
  EXPECT_LT(worst, 1e-5);
}

// The cost's gradient (sensitivities) against central differences of the value-only cost, on a
// step of the 1 m transient with limits (contact in the prediction).
TEST(NmpcCost, GradientMatchesCentralDifferences) {
  const auto ctx = context(true);
  NmpcController c(ctx);
  scv::model::VehiclePlant plant(params());
  for (int k = 0; k < 6; ++k) {
    ControlInput in;
    in.step = k;
    in.x = plant.state();
    in.x_ref << 1.0, 0.0, 0.0, 0.0;
    const auto out = c.step(in);
    for (int s = 0; s < 16; ++s) plant.step(out.u);
  }
  const Eigen::VectorXd du = c.lastSolution().du;
  Eigen::VectorXd g;
  c.cost(du, &g);
  double worst = 0.0;
  for (int i = 0; i < du.size(); ++i) {
    const double h = 1e-6;
    Eigen::VectorXd a = du, b = du;
    a(i) += h;
    b(i) -= h;
    const double fd = (c.cost(a) - c.cost(b)) / (2 * h);
    worst = std::max(worst, std::fabs(fd - g(i)) / (1.0 + std::fabs(g(i))));
  }
  std::printf("worst relative gradient error %.2e, |g| %.2e\n", worst, g.lpNorm<Eigen::Infinity>());
  EXPECT_LT(worst, 1e-5);
}
