#include "scv/control/lmi_rate_problem.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <tuple>

namespace scv::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using scv::sdp::AffineExpr;
using scv::sdp::AffineMatrix;
using scv::sdp::LmiBlock;
using scv::sdp::LmiProblem;
using scv::sdp::SdpEntry;
using scv::sdp::SdpProblem;
using Mat6 = Eigen::Matrix<double, 6, 6>;

bool RateSolution::finite() const {
  return V.allFinite() && std::isfinite(lambda1) && std::isfinite(lambda2) && std::isfinite(slack) &&
         std::isfinite(slack_travel) && Q.allFinite() && Kd.allFinite() && law.Ka.allFinite() && law.K2.allFinite();
}

LmiRateProblem::LmiRateProblem(const scv::model::DiscreteDelayModel& model, const LmiControllerConfig& cfg, double V,
                               const LmiInputBounds& bounds, const Eigen::Vector2d& rate_weight)
    : N_(cfg.horizon), d_(model.d), bounds_(bounds) {
  if (N_ < 0) throw std::invalid_argument("LMI rate problem: horizon must be >= 0");
  if (d_ < 1) throw std::invalid_argument("LMI rate problem: delay d must be >= 1");
  if (model.A.empty() || model.A.size() != model.Ad.size())
    throw std::invalid_argument("LMI rate problem: the model has no polytope vertices");
  if (!(rate_weight.minCoeff() > 0.0)) throw std::invalid_argument("LMI rate problem: rate weights must be > 0");
  // The delay map as in LmiOnlineProblem (choice 8).
  const DelayReduction red = delayReduction(model, V);
  const MatrixXd& Cd = red.Cd;
  r_ = static_cast<int>(Cd.rows());
  Cda_ = MatrixXd::Zero(r_, 6);
  Cda_.leftCols(4) = Cd;
  Qa_.setZero();
  Qa_.topLeftCorner<4, 4>() = cfg.q_weights.asDiagonal();
  Qa_.bottomRightCorner<2, 2>() = cfg.r_weights.asDiagonal();
  Rv_ = rate_weight.asDiagonal();
  Ba_.setZero();
  Ba_.topRows<4>() = model.B;
  Ba_.bottomRows<2>().setIdentity();
  for (size_t v = 0; v < model.A.size(); ++v) {
    Mat6 A = Mat6::Zero();
    A.topLeftCorner<4, 4>() = model.A[v];
    A.topRightCorner<4, 2>() = model.B;
    A.bottomRightCorner<2, 2>().setIdentity();
    Aa_.push_back(A);
    MatrixXd Adr = MatrixXd::Zero(6, r_);
    Adr.topRows(4) = red.Adr[v];
    Adra_.push_back(Adr);
  }

  LmiProblem lp;
  if (N_ > 0) {
    u_first_ = lp.numVariables();
    for (int i = 0; i < N_; ++i) {
      lp.addScalar("v" + std::to_string(i) + "_f");
      lp.addScalar("v" + std::to_string(i) + "_c");
    }
    lambda1_ = lp.addScalar("lambda1");
  }
  lambda2_ = lp.addScalar("lambda2");
  Qv_ = lp.addSymmetricMatrix(6, "Q");
  Kdv_ = lp.addSymmetricMatrix(r_, "Kd");
  Y1_ = lp.addMatrix(2, 6, "Y1");
  Y2_ = lp.addMatrix(2, r_, "Y2");
  slack_ = lp.addScalar("s_rate");
  slack_travel_ = lp.addScalar("s_travel");
  m_dec_ = lp.numVariables();
  // Known data as parameters: xa(k) = [e(k); du(k-1)], then e(k-1), ..., e(k-d), then the bounds.
  std::vector<AffineMatrix> known;
  for (int j = 0; j <= d_; ++j) {
    AffineMatrix x(6, 1);
    const int n = j == 0 ? 6 : 4;  // the past du do not enter (Ada's du columns are 0)
    for (int s = 0; s < n; ++s)
      x(s, 0) = AffineExpr::variable(lp.addScalar("xa(k-" + std::to_string(j) + ")" + std::to_string(s)));
    known.push_back(x);
  }
  for (int c = 0; c < 2; ++c) {
    const auto& b = bounds_.channel[c];
    const std::string ch = std::to_string(c);
    if (b.travel && N_ > 0) {
      p_travel_h_[c] = lp.addScalar("travel_half" + ch);
      p_travel_m_[c] = lp.addScalar("travel_mid" + ch);
    }
    if (b.rate && N_ > 0) p_rate_[c] = lp.addScalar("rate_step" + ch);
    if (b.rate) p_term_rate_[c] = lp.addScalar("terminal_rate_sq" + ch);
    if (b.travel) p_term_travel_[c] = lp.addScalar("terminal_travel_sq" + ch);
  }
  m_par_ = lp.numVariables() - m_dec_;

  const AffineExpr l2 = lp.scalar(lambda2_);
  const MatrixXd Qh = Qa_.cwiseSqrt();
  const MatrixXd Rh = Rv_.cwiseSqrt();
  auto vMove = [&](int i) {
    AffineMatrix u(2, 1);
    u(0, 0) = lp.scalar(u_first_ + 2 * i);
    u(1, 0) = lp.scalar(u_first_ + 2 * i + 1);
    return u;
  };
  const AffineMatrix Q = Qv_.expr(), Kd = Kdv_.expr(), Y1 = Y1_.expr(), Y2 = Y2_.expr();
  const int nv = numVertices();
  for (int v = 0; v < nv; ++v) {
    std::map<int, AffineMatrix> x;  // time offset i -> xa(k+i)
    for (int j = 0; j <= d_; ++j) x[-j] = known[j];
    const MatrixXd Ada = Adra_[v] * Cda_;
    for (int i = 0; i < N_; ++i) x[i + 1] = MatrixXd(Aa_[v]) * x[i] + Ada * x[i - d_] + MatrixXd(Ba_) * vMove(i);
    if (N_ > 0) {  // eq. 27: lambda1 >= the stage costs along the vertex
      const int size = 1 + 6 * (N_ - 1) + 2 * N_;
      LmiBlock& b = lp.addLmi(size, "stage cost, vertex " + std::to_string(v + 1));
      b.set(0, 0, lp.scalar(lambda1_));
      int row = 1;
      for (int i = 1; i <= N_ - 1; ++i, row += 6) b.setSub(row, 0, Qh * x[i]);
      for (int i = 0; i < N_; ++i, row += 2) b.setSub(row, 0, Rh * vMove(i));
      b.setIdentity(1, size - 1);
    }
    if (N_ > 0 || v == 0) {  // eq. 28: the terminal point in the terminal set
      const int size = 1 + 6 + r_ * d_;
      LmiBlock& b = lp.addLmi(size, "terminal bound, vertex " + std::to_string(v + 1));
      b.set(0, 0, 1.0);
      b.setSub(1, 0, x[N_]);
      b.setSub(1, 1, Q);
      for (int j = 1; j <= d_; ++j) {
        const int row = 7 + r_ * (j - 1);
        b.setSub(row, 0, Cda_ * x[N_ - j]);
        b.setSub(row, row, Kd);
      }
    }
  }
  // eq. 30 in the augmented coordinates, per vertex (E1 = Q, E2 = Kd~).
  for (int v = 0; v < nv; ++v) {
    const int o1 = 0, o2 = 6, o3 = 6 + r_, o4 = 12 + r_, o5 = 14 + r_, o6 = 20 + r_, size = 20 + 2 * r_;
    LmiBlock& b = lp.addLmi(size, "decrease, vertex " + std::to_string(v + 1));
    b.setSub(o1, o1, Q);
    b.setSub(o2, o2, Kd);
    b.setSub(o3, o1, MatrixXd(Aa_[v]) * Q + MatrixXd(Ba_) * Y1);
    b.setSub(o3, o2, Adra_[v] * Kd + MatrixXd(Ba_) * Y2);
    b.setSub(o3, o3, Q);
    b.setSub(o4, o1, Rh * Y1);
    b.setSub(o4, o2, Rh * Y2);
    b.setIdentity(o4, 2, l2);
    b.setSub(o5, o1, Qh * Q);
    b.setIdentity(o5, 6, l2);
    b.setSub(o6, o1, Cda_ * Q);
    b.setSub(o6, o6, Kd);
  }
  // The bounds: hard on the free moves, relaxed by s on the terminal set.
  for (int c = 0; c < 2; ++c) {
    const std::string ch = c == 0 ? "fin" : "cavitator";
    AffineExpr du = AffineExpr::variable(m_dec_ + 4 + c);  // du(k-1), a parameter
    for (int j = 0; j < N_; ++j) {
      const AffineExpr v = lp.scalar(u_first_ + 2 * j + c);
      du += v;
      if (p_rate_[c] >= 0) {
        LmiBlock& b = lp.addLmi(2, "rate " + ch + ", move " + std::to_string(j));
        b.set(0, 0, lp.scalar(p_rate_[c]));
        b.set(1, 1, lp.scalar(p_rate_[c]));
        b.set(0, 1, v);
      }
      if (p_travel_h_[c] >= 0) {
        LmiBlock& b = lp.addLmi(2, "travel " + ch + ", move " + std::to_string(j));
        b.set(0, 0, lp.scalar(p_travel_h_[c]));
        b.set(1, 1, lp.scalar(p_travel_h_[c]));
        b.set(0, 1, du - lp.scalar(p_travel_m_[c]));
      }
    }
    if (p_term_rate_[c] >= 0) {  // max |c' v| on the terminal set = sqrt(c' [Y1 Y2] S^-1 [Y1 Y2]' c)
      LmiBlock& b = lp.addLmi(1 + 6 + r_, "terminal rate bound " + ch);
      b.set(0, 0, lp.scalar(p_term_rate_[c]) + lp.scalar(slack_));
      for (int k = 0; k < 6; ++k) b.set(0, 1 + k, Y1(c, k));
      for (int k = 0; k < r_; ++k) b.set(0, 7 + k, Y2(c, k));
      b.setSub(1, 1, Q);
      b.setSub(7, 7, Kd);
    }
    if (p_term_travel_[c] >= 0) {  // max |du_c| on the terminal set = sqrt(Q(4 + c, 4 + c))
      LmiBlock& b = lp.addLmi(1, "terminal travel bound " + ch);
      b.set(0, 0, lp.scalar(p_term_travel_[c]) + lp.scalar(slack_travel_) - Q(4 + c, 4 + c));
    }
  }
  // Each slack weighted relative to its smallest squared bound: relaxing the rate bound (0.08 rad
  // per step) by as much as the travel bound (0.4 rad) would let the terminal law jump.
  const double step = bounds_.minStep(), travel = bounds_.minTravel();
  const double step2 = step * step, travel2 = travel * travel;
  lp.addLmi(1, "rate slack >= 0").set(0, 0, lp.scalar(slack_));
  lp.addLmi(1, "travel slack >= 0").set(0, 0, lp.scalar(slack_travel_));
  lp.addObjective((cfg.slack_weight / (std::isfinite(step2) ? step2 : 1.0)) * lp.scalar(slack_));
  lp.addObjective((cfg.slack_weight / (std::isfinite(travel2) ? travel2 : 1.0)) * lp.scalar(slack_travel_));
  if (N_ > 0) lp.addObjective(lp.scalar(lambda1_));
  lp.addObjective(l2);
  sdp_ = scv::sdp::ParametricSdp(lp.toSdp(), m_dec_);
}

SdpProblem LmiRateProblem::build(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                                 const Eigen::Vector2d& du_prev, double scale) const {
  if (static_cast<int>(past.size()) < d_) throw std::invalid_argument("LmiRateProblem::build: need d past states");
  if (!(scale > 0.0) || !std::isfinite(scale)) throw std::invalid_argument("LmiRateProblem::build: scale must be > 0");
  VectorXd theta = VectorXd::Zero(m_par_);
  theta.segment<4>(0) = e0;
  theta.segment<2>(4) = du_prev;
  for (int j = 1; j <= d_; ++j) theta.segment<4>(6 + 4 * (j - 1)) = past[j - 1];
  for (int c = 0; c < 2; ++c) {
    const auto b = bounds_.channel[c].normalised(scale);  // clamped at 100x the history's norm
    if (p_travel_h_[c] >= 0) {
      theta[p_travel_h_[c] - m_dec_] = 0.5 * (b.hi - b.lo);
      theta[p_travel_m_[c] - m_dec_] = 0.5 * (b.hi + b.lo);
    }
    if (p_rate_[c] >= 0) theta[p_rate_[c] - m_dec_] = b.step;
    if (p_term_rate_[c] >= 0) theta[p_term_rate_[c] - m_dec_] = b.step * b.step;
    if (p_term_travel_[c] >= 0) {
      const double t = std::min(-b.lo, b.hi);
      theta[p_term_travel_[c] - m_dec_] = t * t;
    }
  }
  return sdp_.build(theta);
}

double LmiRateProblem::normalization(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                                     const Eigen::Vector2d& du_prev) const {
  double s = std::max(e0.norm(), du_prev.norm());
  for (int j = 0; j < d_ && j < static_cast<int>(past.size()); ++j) s = std::max(s, past[j].norm());
  return std::isfinite(s) && s > 1e-150 ? s : 1.0;
}

VectorXd LmiRateProblem::scaleSolution(const VectorXd& x, double s) const {
  VectorXd y = (s * s) * x;
  if (N_ > 0) y.segment(u_first_, 2 * N_) = s * x.segment(u_first_, 2 * N_);
  return y;
}

RateSolution LmiRateProblem::extract(const VectorXd& x) const {
  RateSolution s;
  s.V = N_ > 0 ? VectorXd(x.segment(u_first_, 2 * N_)) : VectorXd();
  s.lambda1 = N_ > 0 ? x[lambda1_] : 0.0;
  s.lambda2 = x[lambda2_];
  s.slack = x[slack_];
  s.slack_travel = x[slack_travel_];
  s.Q = Qv_.value(x);
  s.Kd = Kdv_.value(x);
  s.law.Ka = Y1_.value(x) * s.Q.inverse();
  s.law.K2 = Y2_.value(x) * s.Kd.inverse() * Cda_.leftCols(4);
  return s;
}

std::vector<Vec6> LmiRateProblem::predict(int v, const VectorXd& V, const Eigen::Vector4d& e0,
                                          const std::vector<Eigen::Vector4d>& past,
                                          const Eigen::Vector2d& du_prev) const {
  std::map<int, Vec6> x;
  x[0] << e0, du_prev;
  for (int j = 1; j <= d_; ++j) x[-j] << past[j - 1], 0.0, 0.0;
  const MatrixXd Ada = Adra_[v] * Cda_;
  std::vector<Vec6> out;
  for (int i = 0; i < N_; ++i) {
    x[i + 1] = Aa_[v] * x[i] + Ada * x[i - d_] + Ba_ * V.segment<2>(2 * i);
    out.push_back(x[i + 1]);
  }
  return out;
}

LmiRateProblem::Certificate LmiRateProblem::certify(const RateSolution& s, const Eigen::Vector4d& e0,
                                                    const std::vector<Eigen::Vector4d>& past,
                                                    const Eigen::Vector2d& du_prev) const {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  Certificate c;
  c.move_margin = c.rate_margin = c.travel_margin = c.terminal_margin = kInf;
  c.decrease_max_eig = -kInf;
  const MatrixXd Qinv = s.Q.inverse(), Kdinv = s.Kd.inverse();
  for (int ch = 0; ch < 2; ++ch) {
    const auto& b = bounds_.channel[ch];
    double du = du_prev[ch];
    for (int j = 0; j < N_; ++j) {
      const double v = s.V[2 * j + ch];
      du += v;
      if (b.rate) c.move_margin = std::min(c.move_margin, b.step - std::fabs(v));
      if (b.travel) c.move_margin = std::min({c.move_margin, du - b.lo, b.hi - du});
    }
  }
  // The terminal law on the terminal set: max |c' v| = |blkdiag(Q, Kd~)^1/2 [Ka K2~]' c|.
  const MatrixXd Cd = Cda_.leftCols(4);
  const MatrixXd K2r = s.law.K2 * Cd.completeOrthogonalDecomposition().pseudoInverse();
  MatrixXd S = MatrixXd::Zero(6 + r_, 6 + r_);
  S.topLeftCorner(6, 6) = s.Q;
  S.bottomRightCorner(r_, r_) = s.Kd;
  MatrixXd K(2, 6 + r_);
  K << s.law.Ka, K2r;
  for (int ch = 0; ch < 2; ++ch) {
    const auto& b = bounds_.channel[ch];
    if (b.rate) {
      const VectorXd k = K.row(ch).transpose();
      c.rate_margin = std::min(c.rate_margin, b.step - std::sqrt(std::max(0.0, k.dot(S * k))));
    }
    if (b.travel)
      c.travel_margin =
          std::min(c.travel_margin, std::min(-b.lo, b.hi) - std::sqrt(std::max(0.0, s.Q(4 + ch, 4 + ch))));
  }
  const MatrixXd P = s.lambda2 * Qinv, Pd = s.lambda2 * Kdinv;
  for (int v = 0; v < numVertices(); ++v) {
    std::map<int, Vec6> x;
    x[0] << e0, du_prev;
    for (int j = 1; j <= d_; ++j) x[-j] << past[j - 1], 0.0, 0.0;
    const std::vector<Vec6> pred = predict(v, s.V, e0, past, du_prev);
    for (int i = 1; i <= N_; ++i) x[i] = pred[i - 1];
    double level = x[N_].dot(Qinv * x[N_]);
    for (int j = 1; j <= d_; ++j) {
      const VectorXd xi = Cda_ * x[N_ - j];
      level += xi.dot(Kdinv * xi);
    }
    c.terminal_margin = std::min(c.terminal_margin, 1.0 - level);
    MatrixXd Acl(6, 6 + r_);
    Acl << Aa_[v] + Ba_ * s.law.Ka, Adra_[v] + Ba_ * K2r;
    MatrixXd M = Acl.transpose() * P * Acl + K.transpose() * Rv_ * K;
    M.topLeftCorner(6, 6) += Qa_ + Cda_.transpose() * Pd * Cda_ - P;
    M.bottomRightCorner(r_, r_) -= Pd;
    M = 0.5 * (M + M.transpose()).eval();
    const double emax = Eigen::SelfAdjointEigenSolver<MatrixXd>(M, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
    c.decrease_max_eig = std::max(c.decrease_max_eig, emax);
    c.decrease_scale = std::max(c.decrease_scale, P.norm() + Pd.norm() + Qa_.norm() + K.squaredNorm() * Rv_.norm());
  }
  return c;
}

}  // namespace scv::control
