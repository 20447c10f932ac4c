// LmiProblem -> SdpProblem: the SDPA matrices reproduce the LMI blocks exactly for any x.
#include <gtest/gtest.h>

#include <random>

#include "scv/sdp/lmi_problem.hpp"

using namespace scv::sdp;

TEST(LmiProblem, SdpSlackEqualsTheLmiBlocksForRandomPoints) {
  LmiProblem lp;
  const SymMatrixVar Q = lp.addSymmetricMatrix(3, "Q");
  const MatrixVar Y = lp.addMatrix(2, 3, "Y");
  const int t = lp.addScalar("t");
  Eigen::MatrixXd A(3, 3), B(3, 2);
  A << 1, 2, 0, -1, 0.5, 3, 0, 0, 2;
  B << 1, 0, 0, 1, 2, -1;
  LmiBlock& b = lp.addLmi(8, "test");
  b.setSub(0, 0, Q.expr());
  b.setSub(3, 0, A * Q.expr() + B * Y.expr());  // below the diagonal: transpose implied
  b.setSub(3, 3, Q.expr() + AffineMatrix(Eigen::MatrixXd(2.0 * Eigen::MatrixXd::Identity(3, 3))));
  b.setSub(6, 0, Y.expr());
  b.setIdentity(6, 2, lp.scalar(t) - 1.0);
  lp.addObjective(lp.scalar(t) + 5.0);
  EXPECT_EQ(lp.numVariables(), 6 + 6 + 1);
  const SdpProblem p = lp.toSdp();
  ASSERT_NO_THROW(p.validate());
  std::mt19937 rng(3);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd x(lp.numVariables());
    for (int i = 0; i < x.size(); ++i) x[i] = g(rng);
    const Eigen::MatrixXd direct = b.evaluate(x);
    // independent assembly of the expected block from the matrix values
    Eigen::MatrixXd expect = Eigen::MatrixXd::Zero(8, 8);
    const Eigen::MatrixXd Qv = Q.value(x), Yv = Y.value(x);
    expect.block(0, 0, 3, 3) = Qv;
    expect.block(3, 0, 3, 3) = A * Qv + B * Yv;
    expect.block(0, 3, 3, 3) = (A * Qv + B * Yv).transpose();
    expect.block(3, 3, 3, 3) = Qv + 2.0 * Eigen::MatrixXd::Identity(3, 3);
    expect.block(6, 0, 2, 3) = Yv;
    expect.block(0, 6, 3, 2) = Yv.transpose();
    expect.block(6, 6, 2, 2) = (x[t] - 1.0) * Eigen::MatrixXd::Identity(2, 2);
    EXPECT_LT((direct - expect).norm(), 1e-12);
    EXPECT_LT((p.slack(x)[0] - expect).norm(), 1e-12);
    EXPECT_DOUBLE_EQ(lp.objective(x), x[t] + 5.0);
    EXPECT_DOUBLE_EQ(p.c.dot(x) + lp.objectiveOffset(), lp.objective(x));
  }
}

TEST(LmiProblem, OutOfRangeEntryNamesTheBlock) {
  LmiProblem lp;
  LmiBlock& b = lp.addLmi(2, "small");
  try {
    b.set(2, 0, 1.0);
    FAIL() << "no exception";
  } catch (const std::out_of_range& e) {
    EXPECT_NE(std::string(e.what()).find("small"), std::string::npos);
  }
}

TEST(LmiProblem, SymmetricMatrixVariableIndicesAreDistinctAndSymmetric) {
  LmiProblem lp;
  lp.addScalar("a");
  const SymMatrixVar S = lp.addSymmetricMatrix(4, "S");
  std::set<int> seen;
  for (int r = 0; r < 4; ++r)
    for (int c = r; c < 4; ++c) {
      EXPECT_EQ(S.index(r, c), S.index(c, r));
      seen.insert(S.index(r, c));
    }
  EXPECT_EQ(seen.size(), 10u);
  EXPECT_EQ(*seen.begin(), 1);
  EXPECT_EQ(*seen.rbegin(), 10);
}
