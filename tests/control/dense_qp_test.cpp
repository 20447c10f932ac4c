// The dense QP solver (dense_qp.hpp) against Ipopt on the lmpc controller's own QPs (the 1 m step
// with the documented actuator limits, so that travel and rate constraints are active), on
// infeasible problems, and warm against cold.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "scv/control/dense_qp.hpp"
#include "scv/control/lmpc.hpp"
#include "scv/control/qp_ipopt.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"
#include "scv/model/plant.hpp"

using namespace scv::control;

namespace {

ControllerContext limitedContext() {
  const auto p = scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml");
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008);
  ctx.V = p.V;
  for (auto& c : ctx.limits.channel) {  // docs/hil.md defaults, both limits on
    c.travel_limit = true;
    c.rate_limit = true;
  }
  return ctx;
}

LmpcConfig unbudgeted() {
  LmpcConfig c;
  c.time_budget_ms = 0.0;
  return c;
}

// The controller's QPs at the first `steps` steps of the 1 m step on the nonlinear plant.
std::vector<qp::Problem> stepProblems(int steps) {
  LmpcController c(limitedContext(), unbudgeted());
  scv::model::VehiclePlant plant(scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml"));
  const int sub = static_cast<int>(std::lround(0.008 / plant.dt()));
  std::vector<qp::Problem> out;
  for (int k = 0; k < steps; ++k) {
    ControlInput in;
    in.step = k;
    in.t = 0.008 * k;
    in.x = plant.state();
    in.x_ref << 1.0, 0.0, 0.0, 0.0;
    const ControlOutput o = c.step(in);
    out.push_back(c.lastProblem());
    for (int s = 0; s < sub; ++s) plant.step(o.u);
  }
  return out;
}

int activeRows(const qp::Problem& p, const Eigen::VectorXd& z) {
  const qp::OneSidedRows r = qp::rows(p);
  int n = 0;
  for (std::size_t i = 0; i < r.a.size(); ++i) {
    double v = 0.0;
    for (std::size_t k = 0; k < r.a[i].index.size(); ++k) v += r.a[i].value[k] * z[r.a[i].index[k]];
    if (v > r.b[static_cast<Eigen::Index>(i)] - 1e-6) ++n;
  }
  return n;
}

}  // namespace

// Both solvers run at 1e-10 here (ours: relative stationarity and residual, absolute mean
// complementarity mu; Ipopt: its tol). H >= R = 0.1 I, so f(z) - f(z*) >= 0.05 |z - z*|^2, and an
// interior point with m rows and complementarity mu is within a duality gap m mu of f(z*):
// |z - z*| <= sqrt(m mu / 0.05) = sqrt(200e-10 / 0.05) = 6.3e-4 rad for each solver, so the two
// solutions agree to 1.3e-3 rad at worst (measured far below it, as the objective's first-order
// flatness predicts) and the objectives to ~m mu, checked at 1e-7 relative. Our point's KKT
// residual is checked directly.
TEST(DenseQp, AgreesWithIpoptOnTheControllersQps) {
  const std::vector<qp::Problem> problems = stepProblems(40);
  qp::IpoptQpSolver ipopt(1e-10);
  int with_active = 0;
  double worst = 0.0;
  for (std::size_t k = 0; k < problems.size(); ++k) {
    const qp::Problem& p = problems[k];
    qp::Options o;
    o.tolerance = 1e-10;
    const qp::Result ours = qp::solve(p, o);
    ASSERT_EQ(ours.status, qp::Status::kOptimal) << "step " << k;
    const qp::IpoptResult ref = ipopt.solve(p);
    ASSERT_TRUE(ref.solved) << "step " << k << ": " << ref.status;
    EXPECT_NEAR(ours.objective, ref.objective, 1e-7 * (1.0 + std::fabs(ref.objective))) << "step " << k;
    worst = std::max(worst, (ours.z - ref.z).lpNorm<Eigen::Infinity>());
    EXPECT_LT((ours.z - ref.z).lpNorm<Eigen::Infinity>(), 1.3e-3) << "step " << k;
    // KKT of our (z, lambda): stationarity relative to the gradient's scale, complementarity absolute.
    const double scale = 1.0 + p.g.lpNorm<Eigen::Infinity>();
    EXPECT_LT(qp::kktResidual(p, ours.z, ours.lambda), 1e-9 * scale) << "step " << k;
    if (activeRows(p, ref.z) > 0) ++with_active;
  }
  // The step saturates the fins at the start: the comparison covers active constraints.
  EXPECT_GE(with_active, 10);
  std::printf("worst solution difference %.2e rad over %zu QPs (%d with active rows)\n", worst, problems.size(),
              with_active);
}

// Warm (the previous step's solution shifted) and cold starts of the same QP at 1e-10: the same
// bound as above, each within 6.3e-4 rad of the optimum.
TEST(DenseQp, WarmStartGivesTheSameSolution) {
  qp::Options o;
  o.tolerance = 1e-10;
  const std::vector<qp::Problem> problems = stepProblems(30);
  int fewer_or_equal = 0;
  double worst = 0.0;
  for (std::size_t k = 1; k < problems.size(); ++k) {
    const qp::Result cold = qp::solve(problems[k], o);
    const qp::Result prev_sol = qp::solve(problems[k - 1], o);
    qp::WarmStart w;
    const Eigen::Index n = prev_sol.z.size();
    w.z.resize(n);
    w.z.head(n - 2) = prev_sol.z.tail(n - 2);
    w.z.tail(2) = prev_sol.z.tail(2);
    const qp::Result warm = qp::solve(problems[k], o, &w);
    ASSERT_EQ(warm.status, qp::Status::kOptimal);
    EXPECT_LT((warm.z - cold.z).lpNorm<Eigen::Infinity>(), 1.3e-3) << "step " << k;
    EXPECT_NEAR(warm.objective, cold.objective, 1e-7 * (1.0 + std::fabs(cold.objective)));
    worst = std::max(worst, (warm.z - cold.z).lpNorm<Eigen::Infinity>());
    if (warm.iterations <= cold.iterations) ++fewer_or_equal;
  }
  EXPECT_GT(fewer_or_equal, 0);
  std::printf("warm vs cold: worst difference %.2e rad, warm no slower in %d of %zu\n", worst, fewer_or_equal,
              problems.size() - 1);
}

TEST(DenseQp, UnconstrainedIsOneNewtonStep) {
  qp::Problem p;
  p.H = Eigen::Matrix2d{{2.0, 0.5}, {0.5, 1.0}};
  p.g = Eigen::Vector2d(1.0, -1.0);
  const qp::Result r = qp::solve(p);
  ASSERT_EQ(r.status, qp::Status::kOptimal);
  EXPECT_LT((r.z - p.H.ldlt().solve(-p.g)).norm(), 1e-12);
  EXPECT_EQ(r.iterations, 1);
}

TEST(DenseQp, EmptyBoundPairIsInfeasible) {
  qp::Problem p;
  p.H = Eigen::Matrix2d::Identity();
  p.g = Eigen::Vector2d::Zero();
  p.lb = Eigen::Vector2d(0.0, 1.0);
  p.ub = Eigen::Vector2d(1.0, 0.5);
  EXPECT_EQ(qp::solve(p).status, qp::Status::kInfeasible);
  qp::IpoptQpSolver ipopt;
  EXPECT_FALSE(ipopt.solve(p).solved);
}

// Each bound pair admits points but together they do not: z1 - z0 >= 1 with both in [0, 0.5]
// (a rate that cannot be met inside the travel range). Only the IPM's Farkas test can see it.
TEST(DenseQp, InfeasibleRowsAreDetected) {
  qp::Problem p;
  p.H = Eigen::Matrix2d::Identity();
  p.g = Eigen::Vector2d(0.3, -0.2);
  p.lb = Eigen::Vector2d(0.0, 0.0);
  p.ub = Eigen::Vector2d(0.5, 0.5);
  p.D.push_back({{1, 0}, {1.0, -1.0}});
  p.dl = Eigen::VectorXd::Constant(1, 1.0);
  p.du = Eigen::VectorXd::Constant(1, std::numeric_limits<double>::infinity());
  const qp::Result r = qp::solve(p);
  EXPECT_EQ(r.status, qp::Status::kInfeasible) << qp::toString(r.status) << " after " << r.iterations;
  qp::IpoptQpSolver ipopt;
  const qp::IpoptResult ref = ipopt.solve(p);
  EXPECT_TRUE(ref.infeasible) << ref.status;
}

TEST(DenseQp, TimeBudgetStopsTheSolve) {
  const std::vector<qp::Problem> problems = stepProblems(2);
  qp::Options o;
  o.time_budget_ms = 1e-9;
  const qp::Result r = qp::solve(problems[1], o);
  EXPECT_EQ(r.status, qp::Status::kTimeout);
  EXPECT_TRUE(r.z.allFinite());
}
