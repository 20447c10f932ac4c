#pragma once
// A compact dense convex QP solver for the condensed MPC problem (lmpc):
//   min 0.5 z'Hz + g'z   s.t.  lb <= z <= ub,   dl <= D z <= du   (any bound may be +-infinity)
// H symmetric positive definite (n x n, dense), D given as sparse rows (the MPC's rate rows have
// two entries each). Every finite bound becomes one one-sided row a'z <= b; the rows are kept
// sparse, so the Newton matrix H + A' W A costs sum(nnz^2) to form and one dense Cholesky (n^3/3)
// to factor. Method: Mehrotra's predictor-corrector primal-dual interior point
// (Nocedal & Wright, Numerical Optimization, 16.6), written SCS/OSQP style: a work struct and
// short named phases whose times the result reports.
// Infeasibility: a bound pair with lower > upper is reported by the presolve; otherwise the IPM
// reports kInfeasible when its multipliers approach a Farkas certificate (y >= 0, A'y ~ 0, b'y < 0).
#include <Eigen/Dense>
#include <limits>
#include <vector>

namespace scv::control::qp {

struct SparseRow {
  std::vector<int> index;
  std::vector<double> value;
};

struct Problem {
  Eigen::MatrixXd H;         // n x n, symmetric positive definite
  Eigen::VectorXd g;         // n
  Eigen::VectorXd lb, ub;    // n (may be empty: no box); +-infinity for a missing side
  std::vector<SparseRow> D;  // general rows
  Eigen::VectorXd dl, du;    // one per row of D; +-infinity for a missing side
  int n() const { return static_cast<int>(g.size()); }
};

struct Options {
  double tolerance = 1e-9;  // relative stationarity, primal residual and complementarity
  int max_iterations = 40;
  double time_budget_ms = 0.0;  // wall clock; 0: none
};

enum class Status { kOptimal, kInfeasible, kMaxIterations, kTimeout, kNumericalError };
const char* toString(Status s);

// Where the solve spent its time (microseconds, wall clock, steady_clock).
struct Timings {
  double setup_us = 0.0;   // rows, starting point
  double factor_us = 0.0;  // forming and factoring H + A'WA
  double solve_us = 0.0;   // the predictor and corrector back-substitutions and steps
  double total_us = 0.0;
};

struct Result {
  Status status = Status::kNumericalError;
  Eigen::VectorXd z;       // primal solution (the last iterate when not optimal)
  Eigen::VectorXd lambda;  // one multiplier per one-sided row, in the order of rows()
  double objective = 0.0;
  int iterations = 0;
  double stationarity = 0.0;     // ||Hz + g + A'lambda||_inf
  double primal_residual = 0.0;  // max(0, max(a'z - b))
  double mu = 0.0;               // complementarity s'lambda / m
  Timings timings;
};

// A warm start: a primal point near the solution (e.g. the previous plan shifted). The solver
// pushes its slacks into the interior itself; the multipliers restart at 1 (reusing previous ones
// was not tried).
struct WarmStart {
  Eigen::VectorXd z;
};

Result solve(const Problem& p, const Options& o = {}, const WarmStart* warm = nullptr);

// The one-sided rows a'z <= b the solver works on (for tests: KKT residuals of a given point).
struct OneSidedRows {
  std::vector<SparseRow> a;
  Eigen::VectorXd b;
};
OneSidedRows rows(const Problem& p);

// max over the KKT conditions of (z, lambda >= 0) for the rows(p) form: stationarity, primal
// violation and complementarity |lambda_r (b_r - a_r'z)|, each as an absolute inf-norm.
double kktResidual(const Problem& p, const Eigen::VectorXd& z, const Eigen::VectorXd& lambda);

}  // namespace scv::control::qp
