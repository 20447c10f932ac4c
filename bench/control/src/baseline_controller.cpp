#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"

namespace scv::control {

using Eigen::MatrixXd;

RiccatiSolution solveDiscreteRiccati(const MatrixXd& A, const MatrixXd& B, const MatrixXd& Q, const MatrixXd& R,
                                     int max_iterations, double tolerance) {
  const auto n = A.rows();
  if (A.cols() != n || B.rows() != n || Q.rows() != n || Q.cols() != n || R.rows() != B.cols() || R.cols() != B.cols())
    throw std::invalid_argument("solveDiscreteRiccati: inconsistent matrix sizes");
  RiccatiSolution s;
  MatrixXd P = Q;
  for (int it = 1; it <= max_iterations; ++it) {
    const MatrixXd BtP = B.transpose() * P;
    const MatrixXd K = (R + BtP * B).ldlt().solve(BtP * A);
    MatrixXd Pn = Q + A.transpose() * P * (A - B * K);
    Pn = 0.5 * (Pn + Pn.transpose());
    if (!Pn.allFinite()) throw std::runtime_error("solveDiscreteRiccati: iteration diverged (not stabilisable?)");
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    const double scale = std::max(Pn.cwiseAbs().maxCoeff(), 1e-300);
    P = std::move(Pn);
    if (change <= tolerance * scale) {
      s.iterations = it;
      break;
    }
    if (it == max_iterations)
      throw std::runtime_error("solveDiscreteRiccati: no convergence after " + std::to_string(max_iterations) +
                               " iterations (relative change " + std::to_string(change / scale) + ")");
  }
  const MatrixXd BtP = B.transpose() * P;
  s.K = (R + BtP * B).ldlt().solve(BtP * A);
  s.P = P;
  const MatrixXd res = Q + A.transpose() * P * A - A.transpose() * P * B * s.K - P;
  s.residual = res.cwiseAbs().maxCoeff() / std::max(P.cwiseAbs().maxCoeff(), 1e-300);
  return s;
}

void delayAugmentedModel(const scv::model::DiscreteDelayModel& m, int vertex, MatrixXd& Aa, MatrixXd& Ba) {
  if (vertex < 0 || vertex >= static_cast<int>(m.A.size()) || vertex >= static_cast<int>(m.Ad.size()))
    throw std::invalid_argument("delayAugmentedModel: vertex " + std::to_string(vertex) + " does not exist");
  if (m.d < 0) throw std::invalid_argument("delayAugmentedModel: negative delay");
  const int d = m.d;
  const int n = 4 * (d + 1);
  Aa = MatrixXd::Zero(n, n);
  Ba = MatrixXd::Zero(n, 2);
  if (d == 0) {
    Aa.topLeftCorner(4, 4) = m.A[vertex] + m.Ad[vertex];
  } else {
    Aa.block(0, 0, 4, 4) = m.A[vertex];
    Aa.block(0, 4 * d, 4, 4) = m.Ad[vertex];
    for (int i = 1; i <= d; ++i) Aa.block(4 * i, 4 * (i - 1), 4, 4).setIdentity();  // x(k-i+1) -> slot i
  }
  // ZOH maps B through the vertex's own Gamma_i; B_vertex is filled by scv_model (m.B is pi = 0's).
  Ba.topRows(4) = vertex < static_cast<int>(m.B_vertex.size()) ? m.B_vertex[vertex] : m.B;
}

int designVertexIndex(const scv::model::DiscreteDelayModel& m, int requested, const std::string& who) {
  if (requested >= 0) {
    if (requested >= static_cast<int>(m.A.size()))
      throw std::invalid_argument(who + ": design_vertex " + std::to_string(requested) + " out of range (model has " +
                                  std::to_string(m.A.size()) + " vertices)");
    return requested;
  }
  for (std::size_t i = 0; i < m.vertices.size() && i < m.A.size(); ++i)
    if (m.vertices[i].pi1 == 0.0 && m.vertices[i].pi3 == 0.0) return static_cast<int>(i);
  if (m.vertices.empty() && m.A.size() == 1) return 0;  // a single, nominal model
  throw std::invalid_argument(who + ": the discrete model has no pi1 = pi3 = 0 vertex; set mpc." + who +
                              ".design_vertex");
}

void DelayHistory::clear() {
  x_.clear();
  r_.clear();
  pushed_ = 0;
}

void DelayHistory::push(const Eigen::Vector4d& x, const Eigen::Vector4d& r) {
  if (x_.empty()) {
    x_.assign(slots_, x);
    r_.assign(slots_, r);
  } else {
    x_.push_front(x);
    r_.push_front(r);
    x_.pop_back();
    r_.pop_back();
  }
  ++pushed_;
}

void DelayHistory::repeatLast() {
  if (x_.empty()) return;
  x_.push_front(x_.front());
  r_.push_front(r_.front());
  x_.pop_back();
  r_.pop_back();
}

bool DelayHistory::accept(const ControlInput& in, const Eigen::Vector2d& last_u, ControlOutput& out) {
  if (in.x.allFinite() && in.x_ref.allFinite()) {
    push(in.x, in.x_ref);
    return true;
  }
  repeatLast();  // keeps the delay line aligned with time
  out.u = last_u;
  out.status = ControllerStatus::kInvalidInput;
  return false;
}

Eigen::VectorXd DelayHistory::error() const {
  Eigen::VectorXd e(4 * static_cast<Eigen::Index>(slots_));
  for (std::size_t i = 0; i < slots_; ++i) e.segment<4>(4 * static_cast<Eigen::Index>(i)) = x_[i] - r_[i];
  return e;
}

BaselineController::BaselineController(const ControllerContext& ctx, const BaselineConfig& cfg)
    : model_(ctx.model), cfg_(cfg), hist_(ctx.model.d), limits_(ctx.limits) {
  bool any_limit = false;
  for (const auto& l : limits_.channel) any_limit = any_limit || l.travel_limit || l.rate_limit;
  saturation_aware_ = cfg_.saturation == BaselineConfig::Saturation::kOn ||
                      (cfg_.saturation == BaselineConfig::Saturation::kAuto && any_limit);
  vertex_ = designVertexIndex(model_, cfg_.design_vertex, "baseline");
  delayAugmentedModel(model_, vertex_, Aa_, Ba_);
  const auto n = Aa_.rows();
  MatrixXd Q = MatrixXd::Zero(n, n);
  Q.topLeftCorner(4, 4) = (saturation_aware_ ? cfg_.saturation_q_weights : cfg_.q_weights).asDiagonal();
  MatrixXd R = cfg_.r_weights.asDiagonal();
  if (saturation_aware_) {
    // The design state gains the actuator's position y(k-1) and the previous command c(k-1) (both
    // minus trim), the input is the increment v = c(k) - c(k-1):
    //   y(k) = a y(k-1) + (1 - a) c(k)   (the servo's first-order lag over one period, a = e^(-T/tc))
    //   x(k+1) = ... + B y(k),  c(k) = c(k-1) + v
    // with the cost x'Qx + c(k-1)'R c(k-1) + v'Sv: the rate weight S slows the command down to what a
    // rate-limited servo can follow, and the lag is in the prediction.
    for (int i = 0; i < 2; ++i) {
      const double tc = limits_.channel[static_cast<std::size_t>(i)].time_constant_s;
      lag_pole_[i] = tc > 0.0 ? std::exp(-model_.T / tc) : 0.0;
    }
    const Eigen::Matrix2d Aq = lag_pole_.asDiagonal();
    const Eigen::Matrix2d Bq = (Eigen::Vector2d::Ones() - lag_pole_).asDiagonal();
    const MatrixXd Bx = Ba_.topRows(4);
    MatrixXd A2 = MatrixXd::Zero(n + 4, n + 4), B2 = MatrixXd::Zero(n + 4, 2);
    A2.topLeftCorner(n, n) = Aa_;
    A2.block(0, n, 4, 2) = Bx * Aq;              // x(k+1) <- y(k-1)
    A2.block(0, n + 2, 4, 2) = Bx * Bq;          // x(k+1) <- c(k-1)
    A2.block(n, n, 2, 2) = Aq;                   // y(k) <- y(k-1)
    A2.block(n, n + 2, 2, 2) = Bq;               // y(k) <- c(k-1)
    A2.block(n + 2, n + 2, 2, 2).setIdentity();  // c(k) <- c(k-1)
    B2.topRows(4) = Bx * Bq;
    B2.block(n, 0, 2, 2) = Bq;
    B2.block(n + 2, 0, 2, 2).setIdentity();
    MatrixXd Q2 = MatrixXd::Zero(n + 4, n + 4);
    Q2.topLeftCorner(n, n) = Q;
    Q2.block(n + 2, n + 2, 2, 2) = R;
    Aa_ = std::move(A2);
    Ba_ = std::move(B2);
    Q = std::move(Q2);
    R = cfg_.rate_weights.asDiagonal();
  }
  ric_ = solveDiscreteRiccati(Aa_, Ba_, Q, R, cfg_.riccati_max_iterations, cfg_.riccati_tolerance);
  K_ = ric_.K;
  if (!K_.allFinite()) throw std::runtime_error("baseline: LQR gain is not finite");
  reset();
}

void BaselineController::reset() {
  hist_.clear();
  last_u_ = model_.u_trim;
  applied_ = model_.u_trim;
}

Eigen::Vector2d BaselineController::clipToLimits(const Eigen::Vector2d& u) const {
  Eigen::Vector2d c = u;
  for (int i = 0; i < 2; ++i) {
    const ActuatorLimits::Channel& l = limits_.channel[static_cast<std::size_t>(i)];
    if (l.rate_limit) {
      const double step = l.rate_max_rad_s * model_.T;
      c[i] = std::clamp(c[i], last_u_[i] - step, last_u_[i] + step);
    }
    // The previous command is inside the travel range (it was clipped too), so the two ranges
    // overlap and the travel clamp keeps the rate bound (except from a trim outside the range).
    if (l.travel_limit) c[i] = std::clamp(c[i], l.travel_min_rad, l.travel_max_rad);
  }
  return c;
}

ControlOutput BaselineController::step(const ControlInput& in) {
  const StepTimer timer;
  ControlOutput out;
  const bool accepted = hist_.accept(in, last_u_, out);
  Eigen::Vector2d u = last_u_;
  if (accepted) {
    const Eigen::VectorXd e = hist_.error();
    if (saturation_aware_) {
      Eigen::VectorXd ea(e.size() + 4);
      ea << e, applied_ - model_.u_trim, last_u_ - model_.u_trim;
      u = clipToLimits(last_u_ - K_ * ea);
    } else {
      u = model_.u_trim - K_ * e;
    }
    if (!u.allFinite()) {
      u = last_u_;
      out.status = ControllerStatus::kInvalidInput;
    } else {
      out.status = hist_.padded() ? ControllerStatus::kNotReady : ControllerStatus::kOk;
    }
  }
  // What the servo does with the command over this period (the design's prediction of it).
  if (saturation_aware_)
    applied_ = lag_pole_.cwiseProduct(applied_) + (Eigen::Vector2d::Ones() - lag_pole_).cwiseProduct(u);
  last_u_ = u;
  out.u = u;
  return timer.done(out);
}

}  // namespace scv::control
