// The IPM's small dense kernels (small_dense.hpp) against Eigen's general routines on random
// matrices of every size they are instantiated for (1..kMaxFixed) and a few runtime sizes above.
// Tolerances: the kernels are the textbook backward-stable algorithms, so their results differ
// from Eigen's by rounding only: relative errors ~ n * cond * eps. The test matrices have
// cond <= ~1e3 (eigenvalues in [1, 1e3]), n <= 24: 24 * 1e3 * 2.2e-16 ~ 5e-12; the bound 1e-10
// leaves a margin for the two-sided products and would still catch any wrong index (errors O(1)).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <limits>
#include <random>
#include <vector>

#include "scv/sdp/small_dense.hpp"

namespace {

using Eigen::MatrixXd;
using scv::sdp::dense::Kernels;
using scv::sdp::dense::kernelsFor;
using scv::sdp::dense::kMaxFixed;

// Symmetric with the given eigenvalues: Q diag(eig) Q' with a random orthogonal Q.
MatrixXd withEigenvalues(const Eigen::VectorXd& eig, std::mt19937& rng) {
  const int n = static_cast<int>(eig.size());
  std::normal_distribution<double> g;
  MatrixXd R(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) R(i, j) = g(rng);
  const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(R).householderQ();
  MatrixXd A = Q * eig.asDiagonal() * Q.transpose();
  return 0.5 * (A + A.transpose());
}

MatrixXd spd(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 3.0);
  Eigen::VectorXd eig(n);
  for (int i = 0; i < n; ++i) eig[i] = std::pow(10.0, u(rng));  // [1, 1e3]
  return withEigenvalues(eig, rng);
}

MatrixXd randomMatrix(int n, std::mt19937& rng) {
  std::normal_distribution<double> g;
  MatrixXd M(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) M(i, j) = g(rng);
  return M;
}

double relErr(const MatrixXd& a, const MatrixXd& b) { return (a - b).norm() / std::max(1.0, b.norm()); }

std::vector<int> sizes() {
  std::vector<int> s;
  for (int n = 1; n <= kMaxFixed; ++n) s.push_back(n);
  for (int n : {kMaxFixed + 1, kMaxFixed + 4}) s.push_back(n);  // the runtime-size versions
  return s;
}

}  // namespace

TEST(SmallDense, CholeskyAndPositiveDefinitenessMatchEigen) {
  std::mt19937 rng(11);
  for (int n : sizes()) {
    const Kernels& k = kernelsFor(n);
    const MatrixXd A = spd(n, rng);
    MatrixXd L(n, n), U(n, n);
    ASSERT_TRUE(k.cholesky(A.data(), L.data(), U.data(), n)) << n;
    const MatrixXd Le = Eigen::LLT<MatrixXd>(A).matrixL();
    EXPECT_LT(relErr(L, Le), 1e-10) << n;
    EXPECT_EQ(U, MatrixXd(L.transpose())) << n;
    EXPECT_EQ(L.triangularView<Eigen::StrictlyUpper>().toDenseMatrix().norm(), 0.0) << n;
    // Indefinite: one eigenvalue -1 among [1, 1e3] -> rejected; A + t B definite iff t > t*.
    Eigen::VectorXd eig = Eigen::VectorXd::LinSpaced(n, 1.0, 1e3);
    eig[n / 2] = -1.0;
    const MatrixXd Ind = withEigenvalues(eig, rng);
    MatrixXd work(n, n);
    EXPECT_FALSE(k.cholesky(Ind.data(), L.data(), U.data(), n)) << n;
    const MatrixXd I = MatrixXd::Identity(n, n);
    EXPECT_FALSE(k.positiveDefinite(Ind.data(), I.data(), 0.99, work.data(), n)) << n;  // lambda_min -0.01
    EXPECT_TRUE(k.positiveDefinite(Ind.data(), I.data(), 1.01, work.data(), n)) << n;   // +0.01
    // NaN is not positive definite
    MatrixXd Nan = A;
    Nan(n - 1, n - 1) = std::nan("");
    EXPECT_FALSE(k.cholesky(Nan.data(), L.data(), U.data(), n)) << n;
  }
}

TEST(SmallDense, RightSolvesAndProductsMatchEigen) {
  std::mt19937 rng(12);
  for (int n : sizes()) {
    const Kernels& k = kernelsFor(n);
    const MatrixXd A = spd(n, rng), T0 = randomMatrix(n, rng), B = randomMatrix(n, rng);
    MatrixXd L(n, n), U(n, n);
    ASSERT_TRUE(k.cholesky(A.data(), L.data(), U.data(), n));
    // T A^-1 by an independent factorisation (pivoted LU of A')
    const MatrixXd expect = Eigen::FullPivLU<MatrixXd>(A.transpose()).solve(T0.transpose()).transpose();
    MatrixXd T = T0;
    k.rightSolve(L.data(), U.data(), T.data(), n);
    EXPECT_LT(relErr(T, expect), 1e-10) << n;
    // T L'^-1 (L from Eigen's factorisation: the kernel's own L agrees to 1e-10, see above)
    const MatrixXd Le = Eigen::LLT<MatrixXd>(A).matrixL();
    const MatrixXd expect_lt = Le.triangularView<Eigen::Lower>().solve(T0.transpose()).transpose();
    T = T0;
    k.rightSolveLt(L.data(), U.data(), T.data(), n);
    EXPECT_LT(relErr(T, expect_lt), 1e-10) << n;
    MatrixXd C(n, n);
    k.multiply(T0.data(), B.data(), C.data(), n);
    EXPECT_LT(relErr(C, T0 * B), 1e-12) << n;
    k.multiplyAdd(B.data(), T0.data(), C.data(), n);
    EXPECT_LT(relErr(C, T0 * B + B * T0), 1e-12) << n;
  }
}

// The step to the boundary of the cone against the generalized eigenproblem (dX, X) solved by
// Eigen: alpha* = -1 / lambda_min(X^-1/2 dX X^-1/2). The kernel returns a lower bound (the step
// must stay inside) accurate to 1e-7 of lambda_min (bisection) plus the rounding of L^-1 dX L^-T
// (~1e-13 here: X is well conditioned).
TEST(SmallDense, StepToBoundaryMatchesTheGeneralizedEigenvalue) {
  std::mt19937 rng(13);
  for (int n : sizes()) {
    const Kernels& k = kernelsFor(n);
    const MatrixXd X = spd(n, rng);
    MatrixXd dX = randomMatrix(n, rng);
    dX = (10.0 * (dX + dX.transpose())).eval();  // eval: dX is on both sides
    MatrixXd L(n, n), U(n, n), work(n, n);
    ASSERT_TRUE(k.cholesky(X.data(), L.data(), U.data(), n));
    const Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> ges(dX, X, Eigen::EigenvaluesOnly);
    const double lmin = ges.eigenvalues()(0);
    if (lmin >= 0.0) continue;  // no boundary along dX (rare for a random symmetric dX)
    const double exact = -1.0 / lmin;
    const double got = k.stepToBoundary(L.data(), U.data(), X.data(), dX.data(), 1e30, work.data(), n);
    EXPECT_LE(got, exact * (1.0 + 1e-12)) << n;
    EXPECT_GE(got, exact * (1.0 - 2e-7)) << n << ": exact " << exact;
    // inside: X + 0.999 got dX is positive definite; a limit below the exact step is returned as is
    EXPECT_TRUE(Eigen::LLT<MatrixXd>(X + 0.999 * got * dX).info() == Eigen::Success) << n;
    EXPECT_EQ(k.stepToBoundary(L.data(), U.data(), X.data(), dX.data(), 0.5 * exact, work.data(), n), 0.5 * exact);
    // no boundary: dX >= 0 -> the limit
    const MatrixXd psd = dX * dX.transpose();
    EXPECT_EQ(k.stepToBoundary(L.data(), U.data(), X.data(), psd.data(), 7.0, work.data(), n), 7.0) << n;
  }
}

// A block whose spectral radius is 1e4 times |lambda_min| (X = I, dX = Q diag(1e4, ..., 1e4, -1) Q'
// with a random rotation Q, so that the Gershgorin bound the bisection starts from is far below
// lambda_min: the exact step is 1). The bisection's tolerance is relative to lambda_min: the first
// version's, 1e-5 of the spectral radius, returned steps up to 10 % short here.
// Non-finite directions (an overflowed dX) end the bisection and give no step beyond the limit.
TEST(SmallDense, StepToBoundaryIsAccurateOnIllConditionedDirectionsAndEndsOnNonFiniteOnes) {
  std::mt19937 rng(29);
  for (int n : sizes()) {
    if (n < 2) continue;
    const Kernels& k = kernelsFor(n);
    const MatrixXd X = MatrixXd::Identity(n, n);
    Eigen::VectorXd d = Eigen::VectorXd::Constant(n, 1e4);
    d(n - 1) = -1.0;
    const MatrixXd Q = Eigen::HouseholderQR<MatrixXd>(randomMatrix(n, rng)).householderQ();
    MatrixXd dX = Q * d.asDiagonal() * Q.transpose();
    dX = (0.5 * (dX + dX.transpose())).eval();
    MatrixXd L(n, n), U(n, n), work(n, n);
    ASSERT_TRUE(k.cholesky(X.data(), L.data(), U.data(), n));
    const double got = k.stepToBoundary(L.data(), U.data(), X.data(), dX.data(), 1e30, work.data(), n);
    EXPECT_LE(got, 1.0) << n;
    EXPECT_GE(got, 1.0 - 2e-7) << n;
    for (double bad : {std::numeric_limits<double>::infinity(), std::numeric_limits<double>::quiet_NaN(), 1e308}) {
      MatrixXd d2 = dX;
      d2(0, n - 1) = d2(n - 1, 0) = bad;
      const double s = k.stepToBoundary(L.data(), U.data(), X.data(), d2.data(), 0.99, work.data(), n);
      EXPECT_FALSE(s > 0.99) << n << " " << bad;  // returns (the loop ends), never beyond the limit
    }
  }
}

TEST(SmallDense, SizesAboveTheFixedOnesUseTheRuntimeKernels) {
  EXPECT_EQ(&kernelsFor(kMaxFixed + 1), &kernelsFor(kMaxFixed + 30));
  EXPECT_NE(&kernelsFor(kMaxFixed), &kernelsFor(kMaxFixed + 1));
  EXPECT_NE(&kernelsFor(3), &kernelsFor(4));
}

// kernelsFor() uses the AVX build of the Eigen-free kernels on CPUs with AVX (small_dense_avx.hpp):
// the same source without FMA (and the step lengths' reductions written out in a fixed order), so
// every result must be bitwise the baseline build's (on a CPU
// without AVX both are the baseline build and this compares it with itself), at every compile-time
// size and at runtime sizes, including a failing factorisation.
TEST(SmallDense, AvxBuildIsBitwiseTheBaselineBuild) {
  std::mt19937 rng(77);
  std::normal_distribution<double> g;
  for (int n : {1, 2, 3, 5, 8, 10, 11, 14, 18, 20, 23, 54}) {
    const Kernels& k = kernelsFor(n);
    const Kernels& b = scv::sdp::dense::baselineKernelsFor(n);
    const MatrixXd A = spd(n, rng), B = spd(n, rng);
    MatrixXd D = MatrixXd::NullaryExpr(n, n, [&]() { return g(rng); });
    D = (0.5 * (D + D.transpose())).eval();
    MatrixXd L1(n, n), U1(n, n), L2(n, n), U2(n, n), w1(n, n), w2(n, n);
    ASSERT_TRUE(k.cholesky(A.data(), L1.data(), U1.data(), n));
    ASSERT_TRUE(b.cholesky(A.data(), L2.data(), U2.data(), n));
    EXPECT_TRUE(L1 == L2 && U1 == U2) << "cholesky n = " << n;
    for (double t : {0.1, 10.0, 1e3})
      EXPECT_EQ(k.positiveDefinite(A.data(), D.data(), t, w1.data(), n),
                b.positiveDefinite(A.data(), D.data(), t, w2.data(), n))
          << "positiveDefinite n = " << n << " t = " << t;
    MatrixXd T1 = B, T2 = B;
    k.rightSolve(L1.data(), U1.data(), T1.data(), n);
    b.rightSolve(L2.data(), U2.data(), T2.data(), n);
    EXPECT_TRUE(T1 == T2) << "rightSolve n = " << n;
    T1 = B, T2 = B;
    k.rightSolveLt(L1.data(), U1.data(), T1.data(), n);
    b.rightSolveLt(L2.data(), U2.data(), T2.data(), n);
    EXPECT_TRUE(T1 == T2) << "rightSolveLt n = " << n;
    k.multiply(A.data(), D.data(), T1.data(), n);
    b.multiply(A.data(), D.data(), T2.data(), n);
    k.multiplyAdd(B.data(), D.data(), T1.data(), n);
    b.multiplyAdd(B.data(), D.data(), T2.data(), n);
    EXPECT_TRUE(T1 == T2) << "multiply n = " << n;
    Eigen::VectorXd x1 = Eigen::VectorXd::NullaryExpr(n, [&]() { return g(rng); }), x2 = x1;
    scv::sdp::dense::choleskySolveVector(L1.data(), U1.data(), x1.data(), n);
    scv::sdp::dense::baselineCholeskySolveVector(L2.data(), U2.data(), x2.data(), n);
    EXPECT_TRUE(x1 == x2) << "choleskySolveVector n = " << n;
    // step lengths (the tridiagonalisation and the multisection), binding and not
    for (double limit : {1e30, 0.5, 1e-6}) {
      EXPECT_EQ(k.stepToBoundary(L1.data(), U1.data(), A.data(), D.data(), limit, w1.data(), n),
                b.stepToBoundary(L2.data(), U2.data(), A.data(), D.data(), limit, w2.data(), n))
          << "stepToBoundary n = " << n << " limit " << limit;
      EXPECT_EQ(k.stepFromOutside(L1.data(), U1.data(), D.data(), limit, n),
                b.stepFromOutside(L2.data(), U2.data(), D.data(), limit, n))
          << "stepFromOutside n = " << n << " limit " << limit;
    }
    const MatrixXd bad = A - 2.0 * A.norm() * MatrixXd::Identity(n, n);
    EXPECT_FALSE(k.cholesky(bad.data(), L1.data(), U1.data(), n)) << n;
  }
}
