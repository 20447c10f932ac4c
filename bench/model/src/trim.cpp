#include "scv/model/trim.hpp"

#include <cmath>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>
#include <stdexcept>

namespace scv::model {

namespace {
using Ipopt::Index;
using Ipopt::Number;

// Variables y = [theta, delta_f, delta_c]; w = depth_rate + V theta follows from dz/dt.
// Constraints: dw/dt = 0, dq/dt = 0. Objective: delta_f^2 + delta_c^2.
class TrimNlp : public Ipopt::TNLP {
 public:
  TrimNlp(const VehicleDynamics& dyn, const TrimRequest& req) : dyn_(dyn), req_(req) {}

  void states(const Number* y, Vec4& x, Vec4& xd, Vec2& u) const {
    const double V = dyn_.params().V;
    const double theta = y[0];
    x << 0.0, req_.depth_rate + V * theta, theta, 0.0;
    xd = x;
    xd(0) -= req_.depth_rate * dyn_.params().tau();
    u << y[1], y[2];
  }
  Eigen::Vector2d residual(const Number* y) const {
    Vec4 x, xd;
    Vec2 u;
    states(y, x, xd, u);
    const Vec4 dx = dyn_.rhs(x, xd, u);
    return Eigen::Vector2d(dx(1), dx(3));
  }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = 3;
    m = 2;
    nnz_jac_g = 6;
    nnz_h_lag = 0;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index, Number* xl, Number* xu, Index, Number* gl, Number* gu) override {
    if (req_.pitch) {
      xl[0] = xu[0] = *req_.pitch;
    } else {
      xl[0] = -req_.max_pitch;
      xu[0] = req_.max_pitch;
    }
    xl[1] = xl[2] = -req_.max_deflection;
    xu[1] = xu[2] = req_.max_deflection;
    gl[0] = gu[0] = gl[1] = gu[1] = 0.0;
    return true;
  }
  bool get_starting_point(Index, bool, Number* y, bool, Number*, Number*, Index, bool, Number*) override {
    y[0] = req_.pitch.value_or(0.0);
    y[1] = y[2] = 0.0;
    return true;
  }
  bool eval_f(Index, const Number* y, bool, Number& f) override {
    f = y[1] * y[1] + y[2] * y[2];
    return true;
  }
  bool eval_grad_f(Index, const Number* y, bool, Number* g) override {
    g[0] = 0.0;
    g[1] = 2 * y[1];
    g[2] = 2 * y[2];
    return true;
  }
  bool eval_g(Index, const Number* y, bool, Index, Number* g) override {
    const auto r = residual(y);
    g[0] = r(0);
    g[1] = r(1);
    return true;
  }
  bool eval_jac_g(Index, const Number* y, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (!values) {
      for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) iRow[3 * i + j] = i, jCol[3 * i + j] = j;
      return true;
    }
    // Central differences: the right-hand side is piecewise smooth (the planing force has a kink at
    // the contact boundary only), and the problem is tiny.
    for (int j = 0; j < 3; ++j) {
      Number yp[3] = {y[0], y[1], y[2]}, ym[3] = {y[0], y[1], y[2]};
      const double h = 1e-7 * std::max(1.0, std::abs(y[j]));
      yp[j] += h;
      ym[j] -= h;
      const Eigen::Vector2d d = (residual(yp) - residual(ym)) / (2 * h);
      values[j] = d(0);
      values[3 + j] = d(1);
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index, const Number* y, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    sol_[0] = y[0], sol_[1] = y[1], sol_[2] = y[2];
  }

  Number sol_[3] = {0, 0, 0};

 private:
  const VehicleDynamics& dyn_;
  TrimRequest req_;
};

}  // namespace

const char* ipoptStatusName(int status) {
  switch (static_cast<Ipopt::ApplicationReturnStatus>(status)) {
    case Ipopt::Solve_Succeeded:
      return "Solve_Succeeded";
    case Ipopt::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case Ipopt::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case Ipopt::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case Ipopt::Restoration_Failed:
      return "Restoration_Failed";
    case Ipopt::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    default:
      return "Ipopt_Error";
  }
}

TrimResult solveTrim(const VehicleDynamics& dynamics, const TrimRequest& request) {
  if (!std::isfinite(request.depth_rate) || (request.pitch && !std::isfinite(*request.pitch)) ||
      !(request.max_deflection > 0) || !(request.max_pitch > 0))
    throw std::invalid_argument("solveTrim: non-finite or non-positive request");
  Ipopt::SmartPtr<TrimNlp> nlp = new TrimNlp(dynamics, request);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");  // no banner
  app->Options()->SetStringValue("hessian_approximation", "limited-memory");
  app->Options()->SetNumericValue("tol", 1e-12);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
  app->Options()->SetIntegerValue("max_iter", 200);
  // The residuals are O(1-1000) per unit input: keep the problem unscaled and the bounds exact so
  // that constr_viol_tol applies to dw/dt, dq/dt themselves.
  app->Options()->SetStringValue("nlp_scaling_method", "none");
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  TrimResult r;
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    r.status = "Ipopt initialisation failed";
    return r;
  }
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(nlp);
  r.status = ipoptStatusName(static_cast<int>(st));
  if (IsValid(app->Statistics())) r.iterations = app->Statistics()->IterationCount();
  Vec4 xd;
  nlp->states(nlp->sol_, r.x, xd, r.u);
  const Vec4 dx = dynamics.rhs(r.x, xd, r.u, &r.planing);
  r.residual = std::max(std::abs(dx(1)), std::abs(dx(3)));
  r.converged = (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) && r.residual < 1e-6;
  return r;
}

}  // namespace scv::model
