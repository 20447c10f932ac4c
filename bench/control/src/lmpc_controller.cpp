#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"
#include "scv/control/lmpc.hpp"

namespace scv::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;

LmpcConfig parseLmpcConfig(const YAML::Node& mpc, const std::string& file) {
  LmpcConfig c;
  YAML::Node section;  // stays null when absent
  if (mpc.IsDefined() && mpc.IsMap() && mpc["lmpc"]) section = mpc["lmpc"];
  scv::common::ConfigReader r(section, file, "mpc.lmpc");
  c.horizon = r.integer("horizon", c.horizon);
  if (c.horizon < 1 || c.horizon > 200) r.fail("horizon", "must be in [1, 200]");
  const std::vector<double> q = r.numbers("q_weights", std::vector<double>{10.0, 0.1, 10.0, 0.01}, 4);
  for (double v : q)
    if (v < 0.0) r.fail("q_weights", "weights must be >= 0");
  if (q[0] <= 0.0) r.fail("q_weights", "the depth weight must be > 0");
  const std::vector<double> rw = r.numbers("r_weights", std::vector<double>{0.1, 0.1}, 2);
  for (double v : rw)
    if (v <= 0.0) r.fail("r_weights", "weights must be > 0 (the QP's Hessian must be positive definite)");
  c.q_weights = Eigen::Vector4d(q[0], q[1], q[2], q[3]);
  c.r_weights = Eigen::Vector2d(rw[0], rw[1]);
  c.terminal_weight = r.choice("terminal_weight", c.terminal_weight, {"stage", "riccati"});
  c.design_vertex = r.integer("design_vertex", c.design_vertex);
  if (c.design_vertex < -1) r.fail("design_vertex", "must be -1 (the pi = 0 vertex) or a vertex index");
  c.time_budget_ms = r.nonNegative("time_budget_ms", c.time_budget_ms);
  c.warm_start = r.boolean("warm_start", c.warm_start);
  c.tolerance = r.inOpenInterval("tolerance", 0.0, 1e-2, c.tolerance);
  c.max_iterations = r.integer("max_iterations", c.max_iterations);
  if (c.max_iterations < 1) r.fail("max_iterations", "must be >= 1");
  r.rejectUnknown();
  return c;
}

LmpcController::LmpcController(const ControllerContext& ctx, const LmpcConfig& cfg)
    : model_(ctx.model), limits_(ctx.limits), cfg_(cfg), T_(ctx.model.T), hist_(ctx.model.d) {
  vertex_ = designVertexIndex(model_, cfg_.design_vertex, "lmpc");
  for (int c = 0; c < 2; ++c) {
    const auto& l = limits_.channel[static_cast<std::size_t>(c)];
    if (l.travel_limit && !(l.travel_min_rad < l.travel_max_rad))
      throw std::invalid_argument("lmpc: travel range of channel " + std::to_string(c) + " is empty");
    if (l.rate_limit && !(l.rate_max_rad_s > 0.0))
      throw std::invalid_argument("lmpc: rate limit of channel " + std::to_string(c) + " must be > 0");
  }
  MatrixXd Aa, Ba;
  delayAugmentedModel(model_, vertex_, Aa, Ba);
  const int nx = static_cast<int>(Aa.rows()), N = cfg_.horizon, nu = 2;
  MatrixXd Q = MatrixXd::Zero(nx, nx);
  Q.topLeftCorner(4, 4) = cfg_.q_weights.asDiagonal();
  const MatrixXd R = cfg_.r_weights.asDiagonal();
  MatrixXd P = Q;
  if (cfg_.terminal_weight == "riccati") P = solveDiscreteRiccati(Aa, Ba, Q, R).P;
  // Condensing: X(j+1) = Phi_j X(0) + sum_i Gam_ji du(i). The cost's Hessian and linear map are
  // accumulated block-row by block-row, so Gam (N nx x N nu) is never formed whole.
  MatrixXd H = MatrixXd::Zero(N * nu, N * nu);
  F_ = MatrixXd::Zero(N * nu, nx);
  MatrixXd Phi = MatrixXd::Identity(nx, nx);
  MatrixXd Grow = MatrixXd::Zero(nx, N * nu);  // the block row of Gam for X(j+1)
  for (int j = 0; j < N; ++j) {
    // X(j+1) = Aa X(j) + Ba du(j)
    Grow = Aa * Grow;
    Grow.middleCols(j * nu, nu) = Ba;
    Phi = Aa * Phi;
    const MatrixXd& W = j + 1 == N ? P : Q;
    const MatrixXd GtW = Grow.transpose() * W;
    H.noalias() += GtW * Grow;
    F_.noalias() += GtW * Phi;
    H.block(j * nu, j * nu, nu, nu) += R;
  }
  qp_.H = 0.5 * (H + H.transpose());
  qp_.g = VectorXd::Zero(N * nu);
  qp_.lb = VectorXd::Constant(N * nu, -std::numeric_limits<double>::infinity());
  qp_.ub = VectorXd::Constant(N * nu, std::numeric_limits<double>::infinity());
  // Rate rows du(j) - du(j-1) for j >= 1 (j = 0 is a bound on du(0), set per step).
  for (int j = 1; j < N; ++j)
    for (int c = 0; c < nu; ++c)
      if (limits_.channel[static_cast<std::size_t>(c)].rate_limit)
        qp_.D.push_back({{j * nu + c, (j - 1) * nu + c}, {1.0, -1.0}});
  qp_.dl.resize(static_cast<Eigen::Index>(qp_.D.size()));
  qp_.du.resize(static_cast<Eigen::Index>(qp_.D.size()));
  for (std::size_t k = 0; k < qp_.D.size(); ++k) {
    const int c = qp_.D[k].index[0] % nu;
    const double step = limits_.channel[static_cast<std::size_t>(c)].rate_max_rad_s * T_;
    qp_.dl[static_cast<Eigen::Index>(k)] = -step;
    qp_.du[static_cast<Eigen::Index>(k)] = step;
  }
  reset();
}

void LmpcController::reset() {
  hist_.clear();
  plan_.resize(0);
  last_u_ = model_.u_trim;
  result_ = qp::Result{};
}

void LmpcController::setConstraints() {
  const double inf = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 2; ++c) {
    const auto& l = limits_.channel[static_cast<std::size_t>(c)];
    const double trim = model_.u_trim[c];
    const double lo = l.travel_limit ? l.travel_min_rad - trim : -inf;
    const double hi = l.travel_limit ? l.travel_max_rad - trim : inf;
    for (int j = 0; j < cfg_.horizon; ++j) {
      qp_.lb[2 * j + c] = lo;
      qp_.ub[2 * j + c] = hi;
    }
    // The first move's rate is measured from the input commanded last step.
    lo0_[c] = lo;
    hi0_[c] = hi;
    if (l.rate_limit) {
      const double prev = last_u_[c] - trim, step = l.rate_max_rad_s * T_;
      lo0_[c] = std::max(lo, prev - step);
      hi0_[c] = std::min(hi, prev + step);
    }
    qp_.lb[c] = lo0_[c];
    qp_.ub[c] = hi0_[c];
  }
}

Eigen::Vector2d LmpcController::fallbackMove() const {
  Eigen::Vector2d du = plan_.size() >= 4 ? Eigen::Vector2d(plan_.segment<2>(2)) : Eigen::Vector2d::Zero();
  for (int c = 0; c < 2; ++c) {
    // With an empty first-move interval (infeasible), move as far toward the travel range as the rate allows.
    if (lo0_[c] > hi0_[c]) {
      const auto& l = limits_.channel[static_cast<std::size_t>(c)];
      const double prev = last_u_[c] - model_.u_trim[c], step = l.rate_max_rad_s * T_;
      du[c] = std::clamp(std::clamp(prev, l.travel_min_rad - model_.u_trim[c], l.travel_max_rad - model_.u_trim[c]),
                         prev - step, prev + step);
    } else {
      du[c] = std::clamp(du[c], lo0_[c], hi0_[c]);
    }
  }
  return du;
}

ControlOutput LmpcController::step(const ControlInput& in) {
  const StepTimer timer;
  ControlOutput out;
  if (!hist_.accept(in, last_u_, out)) return timer.done(out);
  qp_.g.noalias() = F_ * hist_.error();
  setConstraints();

  qp::Options o;
  o.tolerance = cfg_.tolerance;
  o.max_iterations = cfg_.max_iterations;
  o.time_budget_ms = cfg_.time_budget_ms;
  if (cfg_.time_budget_ms > 0.0 && in.time_left_ms > 0.0)
    o.time_budget_ms = std::min(o.time_budget_ms, in.time_left_ms);
  qp::WarmStart warm;
  const bool use_warm = cfg_.warm_start && plan_.size() == qp_.g.size();
  if (use_warm) {
    const Eigen::Index n = plan_.size();
    warm.z.resize(n);
    warm.z.head(n - 2) = plan_.tail(n - 2);
    warm.z.tail(2) = plan_.tail(2);
  }
  result_ = qp::solve(qp_, o, use_warm ? &warm : nullptr);
  out.iterations = result_.iterations;

  Eigen::Vector2d du;
  if (result_.status == qp::Status::kOptimal && result_.z.allFinite()) {
    plan_ = result_.z;
    du = plan_.head<2>();
    // The IPM's iterate sits inside its bounds up to its tolerance: clip so the command is within them exactly.
    for (int c = 0; c < 2; ++c) du[c] = std::clamp(du[c], lo0_[c], hi0_[c]);
    out.status = hist_.padded() ? ControllerStatus::kNotReady : ControllerStatus::kOk;
  } else {
    du = fallbackMove();
    out.status = result_.status == qp::Status::kTimeout      ? ControllerStatus::kTimeout
                 : result_.status == qp::Status::kInfeasible ? ControllerStatus::kInfeasible
                                                             : ControllerStatus::kFallback;
    // The next warm start and fallback shift this plan again.
    if (plan_.size() == qp_.g.size()) {
      plan_.head(plan_.size() - 2) = plan_.tail(plan_.size() - 2).eval();
      plan_.head<2>() = du;
    }
  }
  const Eigen::Vector2d u = model_.u_trim + du;
  out.u = u.allFinite() ? u : last_u_;
  last_u_ = out.u;
  return timer.done(out);
}

}  // namespace scv::control
