// The LPV matrices re-derived from the parameters, compared with the notes and the paper.
#include <gtest/gtest.h>

#include <unsupported/Eigen/MatrixFunctions>

#include "scv/model/dynamics.hpp"
#include "scv/model/lpv.hpp"
#include "test_numbers.hpp"

using namespace scv::model;
using scv::test::matchesPrinted;

namespace {
// The vehicle body of the benchmark: a cone over the first L/3 and a cylinder over the rest
// (radius R). Mass, first and second moment about the nose, and the transverse inertia of its
// slices (r^2/4 per unit mass), by composite Simpson integration, normalised by pi rho m R^2 L.
Eigen::Matrix2d massMatrixByIntegration(double R, double L) {
  const int N = 30000;  // even; the integrand is piecewise polynomial, the kink at L/3 is a node
  const auto r = [&](double s) { return s < L / 3 ? R * s / (L / 3) : R; };
  double m0 = 0, m1 = 0, m2 = 0, j = 0;
  for (int seg = 0; seg < 2; ++seg) {
    const double a = seg == 0 ? 0 : L / 3, b = seg == 0 ? L / 3 : L, h = (b - a) / N;
    for (int i = 0; i <= N; ++i) {
      const double s = a + i * h, w = (i == 0 || i == N) ? 1 : (i % 2 ? 4 : 2);
      const double area = r(s) * r(s) / (R * R);  // per pi R^2
      m0 += w * h / 3 * area;
      m1 += w * h / 3 * area * s;
      m2 += w * h / 3 * area * s * s;
      j += w * h / 3 * area * r(s) * r(s) / 4;
    }
  }
  Eigen::Matrix2d M;
  M << m0 / L, m1 / L, m1 / L, (m2 + j) / L;
  return M;
}
}  // namespace

TEST(RigidBody, MassMatrixMatchesBodyOfRevolution) {
  // Independent check of M0 = [7/9, 17L/36; 17L/36, 11/60 R^2 + 133/405 L^2] (the paper prints
  // 16L/16 and 11/16 R^2): Simpson is exact for these cubic integrands up to round-off.
  VehicleParams p;
  const Eigen::Matrix2d M = massMatrixByIntegration(p.R, p.L);
  const RigidBodyMatrices rb = rigidBodyMatrices(p);
  EXPECT_LT((M - rb.M0).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(rb.C, 0.0596981, 5e-8);  // notes: C = 0.0596981
}

TEST(RigidBody, ForceModelGivesA0B0) {
  // Independent assembly from the force model: cavitator (at the nose) normal force
  // C V^2/(mL) (delta_c + w/V), fins (at the tail) -n C V^2/(mL) (delta_f + (w + L q)/V), a force at
  // s entering as [1; s], plus the Coriolis terms V [7/9; 17L/36] q of eq. 1. Checked by
  // evaluating both at random (w, q, u).
  VehicleParams p;
  const RigidBodyMatrices rb = rigidBodyMatrices(p);
  const double k = rb.C * p.V * p.V / (p.m * p.L);
  for (int t = 0; t < 20; ++t) {
    const Eigen::Vector4d r = Eigen::Vector4d::Random();
    const double w = r(0), q = r(1), df = 0.1 * r(2), dc = 0.1 * r(3);
    const double Fcav = k * (dc + w / p.V), Ffin = -p.n * k * (df + (w + p.L * q) / p.V);
    const Eigen::Vector2d ref =
        Eigen::Vector2d(Fcav + Ffin, p.L * Ffin) + p.V * q * Eigen::Vector2d(7.0 / 9.0, 17.0 * p.L / 36.0);
    const Eigen::Vector2d got = rb.A0 * Eigen::Vector2d(w, q) + rb.B0 * Eigen::Vector2d(df, dc);
    EXPECT_LT((ref - got).norm(), 1e-9 * (1 + ref.norm()));
  }
}

TEST(LpvModel, CorrectedMatricesMatchTheNotes) {
  // Tolerance: half a unit in the last printed digit (the notes print 5-7 significant digits).
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  EXPECT_TRUE(matchesPrinted(m.kp(0), "-4.41578"));
  EXPECT_TRUE(matchesPrinted(m.kp(1), "5.21705"));
  // Rows of z and theta are kinematics, exact.
  EXPECT_EQ(m.A0.row(0), Eigen::RowVector4d(0, 1, -75, 0));
  EXPECT_EQ(m.A0.row(2), Eigen::RowVector4d(0, 0, 0, 1));
  EXPECT_TRUE(matchesPrinted(m.A0(1, 1), "15.30385"));
  EXPECT_TRUE(matchesPrinted(m.A0(1, 3), "79.94275"));
  EXPECT_TRUE(matchesPrinted(m.A0(3, 1), "-13.27193"));
  EXPECT_TRUE(matchesPrinted(m.A0(3, 3), "-5.83965"));
  EXPECT_EQ(m.A0(1, 0), 0.0);
  EXPECT_EQ(m.A0(1, 2), 0.0);
  // A(2,:) = [4.41578 pi3, ., 4.41578 (pi1 + 1.8 pi3), .], A(4,:) = [-5.21705 pi3, ., -5.21705 (pi1 + 1.8 pi3), .]
  EXPECT_TRUE(matchesPrinted(m.A_pi3(1, 0), "4.41578"));
  EXPECT_TRUE(matchesPrinted(m.A_pi1(1, 2), "4.41578"));
  EXPECT_TRUE(matchesPrinted(m.A_pi3(1, 2) / 1.8, "4.41578"));
  EXPECT_TRUE(matchesPrinted(m.A_pi3(3, 0), "-5.21705"));
  EXPECT_TRUE(matchesPrinted(m.A_pi1(3, 2), "-5.21705"));
  EXPECT_TRUE(matchesPrinted(m.A_pi3(3, 2) / 1.8, "-5.21705"));
  EXPECT_EQ(m.A_pi1(1, 0), 0.0);  // the paper prints pi1 here; it is pi3
  // Ad(2,:) = [-4.41578 pi3, 0.058877 pi1, -4.41578 pi1, 0], Ad(4,:) = [5.21705 pi3, -0.069561 pi1, 5.21705 pi1, 0]
  EXPECT_TRUE(matchesPrinted(m.Ad_pi3(1, 0), "-4.41578"));
  EXPECT_TRUE(matchesPrinted(m.Ad_pi1(1, 1), "0.058877"));
  EXPECT_TRUE(matchesPrinted(m.Ad_pi1(1, 2), "-4.41578"));
  EXPECT_TRUE(matchesPrinted(m.Ad_pi3(3, 0), "5.21705"));
  EXPECT_TRUE(matchesPrinted(m.Ad_pi1(3, 1), "-0.069561"));
  EXPECT_TRUE(matchesPrinted(m.Ad_pi1(3, 2), "5.21705"));
  EXPECT_TRUE(matchesPrinted(m.B(1, 0), "205.94801"));
  EXPECT_TRUE(matchesPrinted(m.B(1, 1), "941.84088"));
  EXPECT_TRUE(matchesPrinted(m.B(3, 0), "-243.31873"));
  EXPECT_TRUE(matchesPrinted(m.B(3, 1), "-752.07606"));
  EXPECT_EQ(m.B.row(0).norm() + m.B.row(2).norm(), 0.0);
  EXPECT_NEAR(m.G(1), 9.81, 1e-13);  // Fg is M0's first column times g, so G = [0; g; 0; 0]
  EXPECT_NEAR(std::abs(m.G(0)) + std::abs(m.G(2)) + std::abs(m.G(3)), 0.0, 1e-13);
}

TEST(LpvModel, PrintedDigitsAgreeWithCorrectedWherePaperIsRight) {
  // Where the paper is not wrong its 2-4 printed digits agree with the re-derivation (tolerance:
  // half a unit in the printed last place): A(2,2) 15.30, A(2,4) 79.94, A(4,2) -13.27, B's w row,
  // B(4,1) -243.31 (printed truncated, not rounded: |diff| < 0.01), |B(4,2)| 752.08, 0.0589, 0.0696.
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  EXPECT_TRUE(matchesPrinted(m.A0(1, 1), "15.30"));
  EXPECT_TRUE(matchesPrinted(m.A0(1, 3), "79.94"));
  EXPECT_TRUE(matchesPrinted(m.A0(3, 1), "-13.27"));
  EXPECT_TRUE(matchesPrinted(m.B(1, 0), "205.95"));
  EXPECT_TRUE(matchesPrinted(m.B(1, 1), "941.84"));
  EXPECT_NEAR(m.B(3, 0), -243.31, 0.01);
  EXPECT_TRUE(matchesPrinted(-m.B(3, 1), "752.08"));  // sign: the paper prints +752.08
  EXPECT_TRUE(matchesPrinted(m.Ad_pi1(1, 1), "0.0589"));
  EXPECT_TRUE(matchesPrinted(-m.Ad_pi1(3, 1), "0.0696"));  // = 5.217/75: the gain is 5.217, not the printed 5.52
  EXPECT_TRUE(matchesPrinted(m.kp(0), "-4.42"));           // printed 4.41 (truncated)
  EXPECT_FALSE(matchesPrinted(m.kp(1), "5.52"));
}

TEST(LpvModel, AsPrintedVariantIsThePrintedEquation10) {
  VehicleParams p;
  p.variant = ModelVariant::kAsPrinted;
  const LpvModel m = buildLpvModel(p);
  const double pi1 = 300, pi3 = 700;
  Mat4 A, Ad;
  A << 0, 1, -75, 0, 4.41 * pi1, 15.30, 4.41 * (pi1 + 1.8 * pi3), 79.94, 0, 0, 0, 1, -5.52 * pi1, -13.27,
      -5.52 * (pi1 + 1.8 * pi3), 0;
  Ad << 0, 0, 0, 0, -4.41 * pi3, -4.41 * pi1, 0.0589 * pi1, 0, 0, 0, 0, 0, 5.52 * pi3, 5.52 * pi1, -0.0696 * pi1, 0;
  EXPECT_LT((m.A(pi1, pi3) - A).cwiseAbs().maxCoeff(), 1e-10);
  EXPECT_LT((m.Ad(pi1, pi3) - Ad).cwiseAbs().maxCoeff(), 1e-10);
  Mat42 B;
  B << 0, 0, 205.95, 941.84, 0, 0, -243.31, 752.08;
  EXPECT_EQ(m.B, B);
  EXPECT_EQ(m.G, Vec4(0, 9.81, 0, 0));
  EXPECT_FALSE(m.delay_factored);
}

TEST(LpvModel, DelayFactorsThroughCd) {
  // Ad(pi) = kp [pi3, pi1] Cd (rank 1), so Ad = Ad Cd^+ Cd; not so for the printed Ad.
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  const Eigen::Matrix<double, 4, 2> Cdp = m.Cd.transpose() * (m.Cd * m.Cd.transpose()).inverse();
  for (const auto& v : m.vertices) {
    const Mat4 Ad = m.Ad(v.pi1, v.pi3);
    EXPECT_LT((Ad - Ad * Cdp * m.Cd).cwiseAbs().maxCoeff(), 1e-9 * (1 + Ad.norm()));
    Vec4 kp4(0, m.kp(0), 0, m.kp(1));
    EXPECT_LT((Ad - kp4 * Eigen::RowVector2d(v.pi3, v.pi1) * m.Cd).norm(), 1e-9 * (1 + Ad.norm()));
  }
  VehicleParams pp;
  pp.variant = ModelVariant::kAsPrinted;
  const LpvModel mp = buildLpvModel(pp);
  const Mat4 Adp = mp.Ad(865.625, 1416.35);
  EXPECT_GT((Adp - Adp * Cdp * m.Cd).norm(), 1.0);
}

TEST(LpvModel, OpenLoopEigenvaluesAtPiZero) {
  // Notes: 0, 0, 4.732 +/- 30.81j (unstable). Tolerance: half a unit of the printed digits.
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  Eigen::EigenSolver<Mat4> es(m.A0);
  std::vector<std::complex<double>> ev(es.eigenvalues().begin(), es.eigenvalues().end());
  std::sort(ev.begin(), ev.end(), [](auto a, auto b) { return std::abs(a) < std::abs(b); });
  EXPECT_LT(std::abs(ev[0]), 1e-9);
  EXPECT_LT(std::abs(ev[1]), 1e-9);
  for (int i = 2; i < 4; ++i) {
    EXPECT_TRUE(matchesPrinted(ev[i].real(), "4.732"));
    EXPECT_TRUE(matchesPrinted(std::abs(ev[i].imag()), "30.81"));
  }
  EXPECT_NEAR(ev[2].imag(), -ev[3].imag(), 1e-9);
}

TEST(LpvModel, TrimInputMatchesNotes) {
  VehicleParams p;
  const LpvModel m = buildLpvModel(p);
  const Vec2 u = trimInput(m);
  EXPECT_TRUE(matchesPrinted(u(0), "0.099326"));
  EXPECT_TRUE(matchesPrinted(u(1), "-0.032135"));
  // B u* + G = 0 exactly in the (w, q) rows; and A(:,1) + Ad(:,1) = 0 at every pi, so any constant
  // depth is an equilibrium with the same u*.
  EXPECT_LT((m.B * u + m.G).norm(), 1e-12);
  for (const auto& v : m.vertices) EXPECT_LT((m.A(v.pi1, v.pi3).col(0) + m.Ad(v.pi1, v.pi3).col(0)).norm(), 1e-9);
}

TEST(LpvModel, PolytopeVerticesFromBounds) {
  VehicleParams p;
  EXPECT_EQ(buildLpvModel(p).vertices.size(), 4u);
  p.pi1_min = 1;
  p.pi1_max = 2;
  p.pi3_min = 3;
  p.pi3_max = 4;
  const auto v = buildLpvModel(p).vertices;
  ASSERT_EQ(v.size(), 4u);
  EXPECT_EQ(v[0].pi1, 1);
  EXPECT_EQ(v[0].pi3, 3);
  EXPECT_EQ(v[1].pi1, 2);
  EXPECT_EQ(v[1].pi3, 3);
  EXPECT_EQ(v[2].pi1, 1);
  EXPECT_EQ(v[2].pi3, 4);
  EXPECT_EQ(v[3].pi1, 2);
  EXPECT_EQ(v[3].pi3, 4);
}

TEST(LpvModel, PiSupremumVersusThePapersBox) {
  // sup pi1 = V^2/(mL) max gamma1: the paper's limit V^2/(mL) = 1562.5 (eq. 11) is wrong since
  // gamma1 -> 1/2 as h' -> infinity; the maximum is ~864.92 at h' ~ 1.79, within 0.1 % of the
  // paper's 865.625. pi3's nominal supremum (~505.8) and its values for Rc -20 % (~1021) do not
  // reproduce the paper's 1416.35 (kept as the default bound, configurable).
  VehicleParams p;
  const PiSupremum s = piSupremum(p);
  EXPECT_NEAR(s.pi1, 865.625, 0.001 * 865.625);
  EXPECT_NEAR(s.h_at_pi1, 1.79, 0.01);
  EXPECT_LT(s.pi1, p.V * p.V / (p.m * p.L) * 0.6);
  // Independent: gamma1 on a fine grid never exceeds the found maximum.
  const double Rp = (cavityAtTransom(p).Rc - p.R) / p.R;
  double gmax = 0;
  for (int i = 1; i < 200000; ++i) gmax = std::max(gmax, planingGamma1(i * 1e-4, Rp));
  EXPECT_NEAR(s.pi1, p.V * p.V / (p.m * p.L) * gmax, 1e-6 * s.pi1);
  EXPECT_NEAR(s.pi3, 505.79, 0.05);
  p.radius_factor = 0.8;
  EXPECT_NEAR(piSupremum(p).pi3, 1020.98, 0.05);
}
