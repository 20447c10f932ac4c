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
