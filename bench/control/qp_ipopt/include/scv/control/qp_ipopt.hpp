#pragma once
// Ipopt (Debian coinor-libipopt) on a qp::Problem: the independent reference for the dense QP
// solver, for tests and benchmarks only (the controller never links it).
#include <string>

#include "scv/control/dense_qp.hpp"

namespace scv::control::qp {

struct IpoptResult {
  std::string status;  // Ipopt's ApplicationReturnStatus, e.g. "Solve_Succeeded"
  bool solved = false;
  bool infeasible = false;  // Infeasible_Problem_Detected
  Eigen::VectorXd z;
  double objective = 0.0;
  int iterations = 0;
  double wall_us = 0.0;  // OptimizeTNLP only (the application is built once per solver object)
};

// One IpoptApplication, reused across solves (as a benchmark of a reused solver should).
class IpoptQpSolver {
 public:
  explicit IpoptQpSolver(double tolerance = 1e-10);
  ~IpoptQpSolver();
  IpoptResult solve(const Problem& p);

 private:
  struct Impl;
  Impl* impl_;
};

}  // namespace scv::control::qp
