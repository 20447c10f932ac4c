#pragma once
// Shared by the IPM tests that compare two solves bit for bit (ipm_cache_test.cpp: the cached
// structure against a fresh solver; ipm_lanes_test.cpp: the vertex lanes against one block at a
// time), and the online problem both solve.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/ipm_solver.hpp"

namespace scv::sdp::testgen {

inline void expectIdenticalMatrices(const std::vector<Eigen::MatrixXd>& a, const std::vector<Eigen::MatrixXd>& b,
                                    const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].rows(), b[k].rows()) << what << " block " << k;
    EXPECT_TRUE(a[k] == b[k]) << what << " block " << k << " differs by " << (a[k] - b[k]).cwiseAbs().maxCoeff();
  }
}

// Bitwise the same result (solve_time_ms aside).
inline void expectIdentical(const SolverResult& a, const SolverResult& b, const std::string& what) {
  EXPECT_EQ(a.status, b.status) << what;
  EXPECT_EQ(a.iterations, b.iterations) << what;
  EXPECT_EQ(a.primal_objective, b.primal_objective) << what;
  EXPECT_EQ(a.dual_objective, b.dual_objective) << what;
  EXPECT_EQ(a.primal_infeasibility, b.primal_infeasibility) << what;
  EXPECT_EQ(a.dual_infeasibility, b.dual_infeasibility) << what;
  ASSERT_EQ(a.x.size(), b.x.size()) << what;
  EXPECT_TRUE(a.x == b.x) << what << " x differs by " << (a.x - b.x).cwiseAbs().maxCoeff();
  expectIdenticalMatrices(a.Z, b.Z, what + " Z");
  expectIdenticalMatrices(a.Y, b.Y, what + " Y");
  ASSERT_EQ(a.checkpoint.x.size(), b.checkpoint.x.size()) << what;
  EXPECT_TRUE(a.checkpoint.x == b.checkpoint.x) << what;
  expectIdenticalMatrices(a.checkpoint.Z, b.checkpoint.Z, what + " checkpoint Z");
  expectIdenticalMatrices(a.checkpoint.Y, b.checkpoint.Y, what + " checkpoint Y");
}

// The normalised online problem at error e0 with a constant history (what the controller solves).
inline SdpProblem onlineProblem(const scv::control::LmiOnlineProblem& prob, const Eigen::Vector4d& e0) {
  const std::vector<Eigen::Vector4d> past(prob.delay(), e0);
  const double sigma = prob.normalization(e0, past);
  std::vector<Eigen::Vector4d> past_n = past;
  for (auto& q : past_n) q /= sigma;
  return prob.build(e0 / sigma, past_n);
}

}  // namespace scv::sdp::testgen
