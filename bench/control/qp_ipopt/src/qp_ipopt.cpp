#include "scv/control/qp_ipopt.hpp"

#include <chrono>
#include <cmath>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>

#include "scv/model/trim.hpp"

namespace scv::control::qp {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// The QP as an NLP: variables z with the box, constraints D z in [dl, du], exact Hessian H.
class QpNlp : public Ipopt::TNLP {
 public:
  explicit QpNlp(const Problem& p) : p_(p) {}
  Eigen::VectorXd sol;
  double obj = 0.0;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = p_.n();
    m = static_cast<Index>(p_.D.size());
    nnz_jac = 0;
    for (const auto& r : p_.D) nnz_jac += static_cast<Index>(r.index.size());
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    const bool box = p_.lb.size() == n;
    for (Index i = 0; i < n; ++i) {
      xl[i] = box && std::isfinite(p_.lb[i]) ? p_.lb[i] : -2e19;
      xu[i] = box && std::isfinite(p_.ub[i]) ? p_.ub[i] : 2e19;
    }
    for (Index k = 0; k < m; ++k) {
      gl[k] = std::isfinite(p_.dl[k]) ? p_.dl[k] : -2e19;
      gu[k] = std::isfinite(p_.du[k]) ? p_.du[k] : 2e19;
    }
    return true;
  }
  bool get_starting_point(Index n, bool, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    for (Index i = 0; i < n; ++i) x[i] = 0.0;
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    f = 0.5 * z.dot(p_.H * z) + p_.g.dot(z);
    return true;
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    const Eigen::Map<const Eigen::VectorXd> z(x, n);
    Eigen::Map<Eigen::VectorXd>(g, n) = p_.H * z + p_.g;
    return true;
  }
  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    for (Index k = 0; k < m; ++k) {
      double v = 0.0;
      const auto& r = p_.D[static_cast<std::size_t>(k)];
      for (std::size_t j = 0; j < r.index.size(); ++j) v += r.value[j] * x[r.index[j]];
      g[k] = v;
    }
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index, Index, Index* irow, Index* jcol, Number* values) override {
    Index e = 0;
    for (std::size_t k = 0; k < p_.D.size(); ++k)
      for (std::size_t j = 0; j < p_.D[k].index.size(); ++j, ++e) {
        if (values) {
          values[e] = p_.D[k].value[j];
        } else {
          irow[e] = static_cast<Index>(k);
          jcol[e] = p_.D[k].index[j];
        }
      }
    return true;
  }
  bool eval_h(Index n, const Number*, bool, Number obj_factor, Index, const Number*, bool, Index, Index* irow,
              Index* jcol, Number* values) override {
    Index e = 0;
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j, ++e) {
        if (values) {
          values[e] = obj_factor * p_.H(i, j);
        } else {
          irow[e] = i;
          jcol[e] = j;
        }
      }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number f, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    sol = Eigen::Map<const Eigen::VectorXd>(x, n);
    obj = f;
  }

 private:
  const Problem& p_;
};

}  // namespace

struct IpoptQpSolver::Impl {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app;
};

IpoptQpSolver::IpoptQpSolver(double tolerance) : impl_(new Impl) {
  impl_->app = IpoptApplicationFactory();
  auto o = impl_->app->Options();
  o->SetIntegerValue("print_level", 0);
  o->SetStringValue("sb", "yes");
  o->SetNumericValue("tol", tolerance);
  o->SetIntegerValue("max_iter", 500);
  // A convex QP: tell Ipopt, so that it skips the Hessian's inertia correction work it can.
  o->SetStringValue("hessian_constant", "yes");
  o->SetStringValue("jac_c_constant", "yes");
  o->SetStringValue("jac_d_constant", "yes");
  // Compare against the problem's own bounds, not relaxed ones.
  o->SetNumericValue("bound_relax_factor", 0.0);
  impl_->app->Initialize();
}

IpoptQpSolver::~IpoptQpSolver() { delete impl_; }

IpoptResult IpoptQpSolver::solve(const Problem& p) {
  Ipopt::SmartPtr<QpNlp> nlp = new QpNlp(p);
  const auto t0 = std::chrono::steady_clock::now();
  const Ipopt::ApplicationReturnStatus st = impl_->app->OptimizeTNLP(nlp);
  IpoptResult r;
  r.wall_us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  r.status = scv::model::ipoptStatusName(static_cast<int>(st));
  r.solved = st == Ipopt::Solve_Succeeded;
  r.infeasible = st == Ipopt::Infeasible_Problem_Detected;
  r.z = nlp->sol;
  r.objective = nlp->obj;
  if (IsValid(impl_->app->Statistics())) r.iterations = impl_->app->Statistics()->IterationCount();
  return r;
}

}  // namespace scv::control::qp
