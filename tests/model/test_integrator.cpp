// The DDE RK4 integrator: convergence at its design order on delay equations with known solutions.
#include <gtest/gtest.h>

#include <cmath>

#include "scv/model/delay_rk4.hpp"

using scv::model::DelayRk4;
using Vec1 = Eigen::Matrix<double, 1, 1>;

namespace {
// Delay equations with a known, non-polynomial solution (a polynomial one would be integrated
// exactly by RK4 + cubic Hermite and show no order at all):
//   x'(t) = g(t) + x*(t - 1) - x(t - 1),  x = 0 for t <= 0,
// whose solution is x* itself when x*' = g. The delayed value enters through the interpolant, so
// its error shows in the result.
double smoothExact(double t) { return t <= 0 ? 0.0 : 1 - std::cos(t); }  // x*' = sin t

double errorSmooth(int n_per_unit) {
  const double h = 1.0 / n_per_unit;
  DelayRk4<1> integ(h, 1.0, 0.0, Vec1(0.0), Vec1(0.0), 1.0);
  const auto f = [](double t, const Vec1&, const Vec1& xd) { return Vec1(std::sin(t) + smoothExact(t - 1) - xd(0)); };
  for (int k = 0; k < 3 * n_per_unit; ++k) integ.step(f);
  return std::abs(integ.state()(0) - smoothExact(integ.time()));
}

// Same construction with a piecewise-constant input that jumps at the step boundary t = 0.5:
// x*' = cos t before, -1 after (x* = sin t, then sin 0.5 - (t - 0.5)).
double jumpExact(double t) {
  if (t <= 0) return 0.0;
  return t <= 0.5 ? std::sin(t) : std::sin(0.5) - (t - 0.5);
}

double errorJump(int n_per_unit, bool tell_integrator) {
  const double h = 1.0 / n_per_unit;
  DelayRk4<1> integ(h, 1.0, 0.0, Vec1(0.0), Vec1(0.0), 1.0);
  for (int k = 0; k < 2 * n_per_unit; ++k) {
    const bool before = k < n_per_unit / 2;
    if (k == n_per_unit / 2 && tell_integrator) integ.invalidateDerivative();  // the input changes here
    const auto f = [before](double t, const Vec1&, const Vec1& xd) {
      return Vec1((before ? std::cos(t) : -1.0) + jumpExact(t - 1) - xd(0));
    };
    integ.step(f);
  }
  return std::abs(integ.state()(0) - jumpExact(integ.time()));
}

double order(double e_coarse, double e_fine) { return std::log2(e_coarse / e_fine); }
}  // namespace

TEST(DelayRk4, FourthOrderOnUnitDelay) {
  // The breakpoints (t = 0, 1, 2) lie on the grid, so the scheme should show its full 4th order;
  // cubic Hermite interpolation of the delayed stage values is what makes that possible (linear
  // interpolation would give 2nd order).
  std::vector<double> e;
  for (int n : {5, 10, 20, 40}) e.push_back(errorSmooth(n));
  for (std::size_t i = 0; i + 1 < e.size(); ++i) {
    const double p = order(e[i], e[i + 1]);
    EXPECT_GT(p, 3.7) << "observed order " << p << " between refinements " << i << " and " << i + 1;
    EXPECT_LT(p, 4.5);
  }
  EXPECT_LT(e.back(), 1e-7);
}

TEST(DelayRk4, FourthOrderOnNegativeUnitDelayByMethodOfSteps) {
  // x' = -x(t - 1), x = 1 for t <= 0: [0,1] 1 - t, [1,2] 1 - t + (t-1)^2/2, [2,3] ... - (t-2)^3/6.
  // Piecewise polynomial: RK4 + Hermite reproduce it to round-off at any step.
  for (int n : {4, 10}) {
    DelayRk4<1> integ(1.0 / n, 1.0, 0.0, Vec1(1.0), Vec1(1.0), 1.0);
    const auto f = [](double, const Vec1&, const Vec1& xd) { return Vec1(-xd); };
    for (int k = 0; k < 3 * n; ++k) integ.step(f);
    const double t = 3.0;
    EXPECT_NEAR(integ.state()(0), 1 - t + std::pow(t - 1, 2) / 2 - std::pow(t - 2, 3) / 6, 1e-13);
  }
}

TEST(DelayRk4, FourthOrderOnNegativeUnitDelayOverEightUnits) {
  // Same equation further out: on [k, k+1] the solution has degree k+1, beyond what RK4 + cubic
  // Hermite reproduce exactly, so the error shows the design order. Method of steps, closed form:
  //   x(t) = sum_{j=0}^{floor(t)+1} (-1)^j (t - j + 1)^j / j!
  const auto exact = [](double t) {
    double s = 0, fact = 1;
    for (int j = 0; j <= static_cast<int>(std::floor(t)) + 1; ++j) {
      if (j > 0) fact *= j;
      s += std::pow(-1.0, j) * std::pow(t - j + 1, j) / fact;
    }
    return s;
  };
  EXPECT_NEAR(exact(2.5), 1 - 2.5 + 1.5 * 1.5 / 2 - 0.5 * 0.5 * 0.5 / 6, 1e-15);
  std::vector<double> e;
  for (int n : {5, 10, 20, 40}) {
    DelayRk4<1> integ(1.0 / n, 1.0, 0.0, Vec1(1.0), Vec1(1.0), 1.0);
    const auto f = [](double, const Vec1&, const Vec1& xd) { return Vec1(-xd); };
    for (int k = 0; k < 8 * n; ++k) integ.step(f);
    e.push_back(std::abs(integ.state()(0) - exact(8.0)));
  }
  for (std::size_t i = 0; i + 1 < e.size(); ++i) {
    const double p = order(e[i], e[i + 1]);
    EXPECT_GT(p, 3.7) << "observed order " << p << " (errors " << e[i] << ", " << e[i + 1] << ")";
    EXPECT_LT(p, 4.5);
  }
}

TEST(DelayRk4, FourthOrderWithInputJumpAtAStepBoundary) {
  // Left/right derivatives are kept per interval: the jump of the input at t = 0.5 does not cost
  // order. If the integrator is not told (it then reuses the old right-hand side's derivative as
  // the new interval's start derivative), the order drops: the test can fail.
  std::vector<double> e, bad;
  for (int n : {10, 20, 40, 80}) {
    e.push_back(errorJump(n, true));
    bad.push_back(errorJump(n, false));
  }
  for (std::size_t i = 0; i + 1 < e.size(); ++i) {
    const double p = order(e[i], e[i + 1]);
    EXPECT_GT(p, 3.7) << "observed order " << p;
    EXPECT_LT(order(bad[i], bad[i + 1]), 3.0);
  }
}

TEST(DelayRk4, NonGridDelayStillConvergesAtHighOrder) {
  // tau = 0.73 is not a multiple of h = 2/n: the delayed points fall inside the stored intervals.
  // Same construction as above: x' = sin t + x*(t - tau) - x(t - tau), x* = 1 - cos t (t > 0).
  // x*(t - tau) has a second-derivative jump at t = tau, inside a step, which costs one order
  // there: at least 3rd order overall.
  const double tau = 0.73, T = 2.0;
  const auto run = [&](int n) {
    DelayRk4<1> integ(T / n, tau, 0.0, Vec1(0.0), Vec1(0.0), 1.0);
    const auto f = [&](double t, const Vec1&, const Vec1& xd) {
      return Vec1(std::sin(t) + smoothExact(t - tau) - xd(0));
    };
    for (int k = 0; k < n; ++k) integ.step(f);
    return std::abs(integ.state()(0) - smoothExact(T));
  };
  const double e1 = run(40), e2 = run(80), e3 = run(160);
  EXPECT_GT(order(e1, e2), 2.8) << e1 << " " << e2;
  EXPECT_GT(order(e2, e3), 2.8) << e2 << " " << e3;
  EXPECT_LT(e3, 1e-7);
}

TEST(DelayRk4, RejectsDelayShorterThanTheStepOrLongerThanHistory) {
  EXPECT_THROW(DelayRk4<1>(0.01, 0.005, 0.0, Vec1(0.0), Vec1(0.0), 1.0), std::invalid_argument);
  DelayRk4<1> integ(0.01, 0.5, 0.0, Vec1(0.0), Vec1(0.0), 1.0);
  EXPECT_THROW(integ.setDelay(2.0), std::invalid_argument);
  EXPECT_NO_THROW(integ.setDelay(1.0));
}

TEST(StateHistory, HermiteIsExactForCubics) {
  // x(t) = t^3 - 2t^2 + t stored with its derivative: interpolation is exact between grid points.
  scv::model::StateHistory<1> h(0.0, 0.1, Vec1(0.0), 1.0);
  const auto x = [](double t) { return t * t * t - 2 * t * t + t; };
  const auto dx = [](double t) { return 3 * t * t - 4 * t + 1; };
  for (int k = 0; k <= 5; ++k) h.push(Vec1(x(0.1 * k)), Vec1(dx(0.1 * k)));
  for (double t : {0.01, 0.15, 0.2, 0.333, 0.49, 0.5}) EXPECT_NEAR(h.at(t)(0), x(t), 1e-14) << t;
  EXPECT_EQ(h.at(-0.3)(0), 0.0);  // prehistory
  EXPECT_THROW(h.at(0.6), std::out_of_range);
}
