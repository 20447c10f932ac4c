#include "scv/control/dense_qp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

namespace scv::control::qp {

namespace {

using Clock = std::chrono::steady_clock;
double usSince(Clock::time_point t0) { return std::chrono::duration<double, std::micro>(Clock::now() - t0).count(); }

// The iterate and the scratch space of one solve: z, slacks s = b - Az >= 0, multipliers lambda >= 0.
struct Work {
  const Problem* p = nullptr;
  OneSidedRows r;
  int n = 0, m = 0;
  Eigen::VectorXd z, s, lambda;
  Eigen::VectorXd rd, rp;  // rd = Hz + g + A'lambda, rp = Az + s - b
  Eigen::MatrixXd M;       // H + A' diag(lambda / s) A
  Eigen::LLT<Eigen::MatrixXd> llt;
  Eigen::VectorXd dz, ds, dl, rhs, tmp;
  double mu = 0.0;
};

double rowDot(const SparseRow& a, const Eigen::VectorXd& z) {
  double v = 0.0;
  for (std::size_t k = 0; k < a.index.size(); ++k) v += a.value[k] * z[a.index[k]];
  return v;
}
void addRowTimes(const SparseRow& a, double c, Eigen::VectorXd& y) {  // y += c a
  for (std::size_t k = 0; k < a.index.size(); ++k) y[a.index[k]] += c * a.value[k];
}

// Phase: residuals of the current iterate.
void residuals(Work& w) {
  const Problem& p = *w.p;
  w.rd.noalias() = p.H * w.z;
  w.rd += p.g;
  for (int i = 0; i < w.m; ++i) {
    addRowTimes(w.r.a[i], w.lambda[i], w.rd);
    w.rp[i] = rowDot(w.r.a[i], w.z) + w.s[i] - w.r.b[i];
  }
  w.mu = w.m > 0 ? w.s.dot(w.lambda) / w.m : 0.0;
}

// Phase: form and factor M = H + A' W A, W = diag(lambda / s).
bool factor(Work& w) {
  w.M = w.p->H;
  for (int i = 0; i < w.m; ++i) {
    const SparseRow& a = w.r.a[i];
    const double wi = w.lambda[i] / w.s[i];
    for (std::size_t k = 0; k < a.index.size(); ++k)
      for (std::size_t l = 0; l < a.index.size(); ++l) w.M(a.index[k], a.index[l]) += wi * a.value[k] * a.value[l];
  }
  w.llt.compute(w.M);
  return w.llt.info() == Eigen::Success;
}

// Phase: the Newton direction for the complementarity target rc (S Lambda + S dlambda + Lambda ds = rc
// is written as Lambda ds + S dlambda = rc - S Lambda e). Eliminating ds = -rp - A dz and dlambda:
//   M dz = -rd - A' S^-1 (rc - S Lambda e + Lambda rp)
void direction(Work& w, const Eigen::VectorXd& rc) {
  w.rhs = -w.rd;
  for (int i = 0; i < w.m; ++i) {
    const double t = (rc[i] - w.s[i] * w.lambda[i] + w.lambda[i] * w.rp[i]) / w.s[i];
    addRowTimes(w.r.a[i], -t, w.rhs);
  }
  w.dz = w.llt.solve(w.rhs);
  for (int i = 0; i < w.m; ++i) {
    w.ds[i] = -w.rp[i] - rowDot(w.r.a[i], w.dz);
    w.dl[i] = (rc[i] - w.s[i] * w.lambda[i] - w.lambda[i] * w.ds[i]) / w.s[i];
  }
}

// Largest alpha > 0 with v + alpha dv >= 0 (infinity when no entry decreases).
double maxStep(const Eigen::VectorXd& v, const Eigen::VectorXd& dv) {
  double a = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (dv[i] < 0.0) a = std::min(a, -v[i] / dv[i]);
  return a;
}

// Phase: starting point. z from the warm start (or 0); slacks and multipliers pushed into the
// interior at the scale of the rows' right-hand sides.
void start(Work& w, const WarmStart* warm) {
  w.z = (warm && warm->z.size() == w.n) ? warm->z : Eigen::VectorXd::Zero(w.n);
  double scale = 1e-2;
  for (int i = 0; i < w.m; ++i) scale = std::max(scale, std::fabs(w.r.b[i]));
  scale = std::min(scale, 1.0);
  for (int i = 0; i < w.m; ++i) {
    w.s[i] = std::max(w.r.b[i] - rowDot(w.r.a[i], w.z), 0.1 * scale);
    w.lambda[i] = 1.0;
  }
}

bool converged(const Work& w, double tol, double g_scale, double b_scale) {
  return w.rd.lpNorm<Eigen::Infinity>() <= tol * g_scale &&
         (w.m == 0 || w.rp.lpNorm<Eigen::Infinity>() <= tol * b_scale) && w.mu <= tol;
}

// Farkas: y = lambda / |lambda|_1 with A'y ~ 0 and b'y < 0 proves Az <= b empty.
bool farkas(const Work& w) {
  const double l1 = w.lambda.lpNorm<1>();
  if (l1 < 1e6) return false;
  Eigen::VectorXd aty = Eigen::VectorXd::Zero(w.n);
  double bty = 0.0;
  for (int i = 0; i < w.m; ++i) {
    addRowTimes(w.r.a[i], w.lambda[i] / l1, aty);
    bty += w.r.b[i] * w.lambda[i] / l1;
  }
  return aty.lpNorm<Eigen::Infinity>() < 1e-6 && bty < -1e-8;
}

}  // namespace

const char* toString(Status s) {
  switch (s) {
    case Status::kOptimal:
      return "optimal";
    case Status::kInfeasible:
      return "infeasible";
    case Status::kMaxIterations:
      return "max_iterations";
    case Status::kTimeout:
      return "timeout";
    case Status::kNumericalError:
      return "numerical_error";
  }
  return "unknown";
}

OneSidedRows rows(const Problem& p) {
  OneSidedRows r;
  std::vector<double> b;
  const int n = p.n();
  auto add = [&](SparseRow a, double rhs) {
    r.a.push_back(std::move(a));
    b.push_back(rhs);
  };
  if (p.lb.size() == n && p.ub.size() == n)
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(p.ub[i])) add({{i}, {1.0}}, p.ub[i]);
      if (std::isfinite(p.lb[i])) add({{i}, {-1.0}}, -p.lb[i]);
    }
  for (std::size_t k = 0; k < p.D.size(); ++k) {
    if (std::isfinite(p.du[static_cast<Eigen::Index>(k)])) add(p.D[k], p.du[static_cast<Eigen::Index>(k)]);
    if (std::isfinite(p.dl[static_cast<Eigen::Index>(k)])) {
      SparseRow neg = p.D[k];
      for (double& v : neg.value) v = -v;
      add(std::move(neg), -p.dl[static_cast<Eigen::Index>(k)]);
    }
  }
  r.b = Eigen::Map<Eigen::VectorXd>(b.data(), static_cast<Eigen::Index>(b.size()));
  return r;
}

double kktResidual(const Problem& p, const Eigen::VectorXd& z, const Eigen::VectorXd& lambda) {
  const OneSidedRows r = rows(p);
  Eigen::VectorXd st = p.H * z + p.g;
  double worst = 0.0;
  for (std::size_t i = 0; i < r.a.size(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    addRowTimes(r.a[i], lambda[ii], st);
    const double slack = r.b[ii] - rowDot(r.a[i], z);
    worst = std::max({worst, -slack, -lambda[ii], std::fabs(lambda[ii] * slack)});
  }
  return std::max(worst, st.lpNorm<Eigen::Infinity>());
}

Result solve(const Problem& p, const Options& o, const WarmStart* warm) {
  const auto t0 = Clock::now();
  Result res;
  Work w;
  w.p = &p;
  w.n = p.n();
  // Presolve: a bound pair that admits nothing.
  bool empty = false;
  if (p.lb.size() == w.n && p.ub.size() == w.n)
    for (int i = 0; i < w.n; ++i) empty = empty || p.lb[i] > p.ub[i];
  for (Eigen::Index k = 0; k < p.dl.size(); ++k) empty = empty || p.dl[k] > p.du[k];
  w.r = rows(p);
  w.m = static_cast<int>(w.r.a.size());
  if (empty) {
    res.status = Status::kInfeasible;
    res.z = Eigen::VectorXd::Zero(w.n);
    res.lambda = Eigen::VectorXd::Zero(w.m);
    res.timings.total_us = res.timings.setup_us = usSince(t0);
    return res;
  }
  w.s.resize(w.m);
  w.lambda.resize(w.m);
  w.rp.resize(w.m);
  w.ds.resize(w.m);
  w.dl.resize(w.m);
  start(w, warm);
  const double g_scale = 1.0 + p.g.lpNorm<Eigen::Infinity>();
  const double b_scale = 1.0 + (w.m > 0 ? w.r.b.lpNorm<Eigen::Infinity>() : 0.0);
  res.timings.setup_us = usSince(t0);

  Eigen::VectorXd rc(w.m), dz_aff, ds_aff(w.m), dl_aff(w.m);
  res.status = Status::kMaxIterations;
  for (int it = 0;; ++it) {
    residuals(w);
    res.iterations = it;
    if (converged(w, o.tolerance, g_scale, b_scale)) {
      res.status = Status::kOptimal;
      break;
    }
    if (farkas(w)) {
      res.status = Status::kInfeasible;
      break;
    }
    if (it >= o.max_iterations) break;
    if (o.time_budget_ms > 0.0 && usSince(t0) > 1e3 * o.time_budget_ms) {
      res.status = Status::kTimeout;
      break;
    }
    auto tf = Clock::now();
    if (!factor(w)) {
      res.status = Status::kNumericalError;
      break;
    }
    res.timings.factor_us += usSince(tf);
    const auto ts = Clock::now();
    // Predictor (affine scaling): complementarity target 0.
    rc.setZero();
    direction(w, rc);
    const double ap = std::min(1.0, maxStep(w.s, w.ds)), ad = std::min(1.0, maxStep(w.lambda, w.dl));
    const double mu_aff = w.m > 0 ? (w.s + ap * w.ds).dot(w.lambda + ad * w.dl) / w.m : 0.0;
    const double sigma = w.mu > 0.0 ? std::pow(mu_aff / w.mu, 3) : 0.0;
    // Corrector: centring sigma mu and the second-order term ds_aff dlambda_aff.
    dz_aff = w.dz;
    ds_aff = w.ds;
    dl_aff = w.dl;
    for (int i = 0; i < w.m; ++i) rc[i] = sigma * w.mu - ds_aff[i] * dl_aff[i];
    direction(w, rc);
    // One step length for primal and dual, 0.995 of the way to the boundary.
    const double alpha = std::min(1.0, 0.995 * std::min(maxStep(w.s, w.ds), maxStep(w.lambda, w.dl)));
    w.z += alpha * w.dz;
    w.s += alpha * w.ds;
    w.lambda += alpha * w.dl;
    res.timings.solve_us += usSince(ts);
    if (!w.z.allFinite() || !w.lambda.allFinite()) {
      res.status = Status::kNumericalError;
      break;
    }
  }
  res.z = w.z;
  res.lambda = w.lambda;
  res.objective = 0.5 * w.z.dot(p.H * w.z) + p.g.dot(w.z);
  res.stationarity = w.rd.lpNorm<Eigen::Infinity>();
  double viol = 0.0;
  for (int i = 0; i < w.m; ++i) viol = std::max(viol, rowDot(w.r.a[i], w.z) - w.r.b[i]);
  res.primal_residual = viol;
  res.mu = w.mu;
  res.timings.total_us = usSince(t0);
  return res;
}

}  // namespace scv::control::qp
