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

RateTerminalShape RateTerminalShape::of(const RateSolution& s) {
  if (!(s.lambda2 > 0.0) || !std::isfinite(s.lambda2))
    throw std::invalid_argument("RateTerminalShape: the solution's lambda2 must be > 0");
  RateTerminalShape t;
  t.Q = s.Q / s.lambda2;
  t.Kd = s.Kd / s.lambda2;
  t.Y1 = s.Y1 / s.lambda2;
  t.Y2 = s.Y2 / s.lambda2;
  return t;
}

LmiRateProblem::LmiRateProblem(const scv::model::DiscreteDelayModel& model, const LmiControllerConfig& cfg, double V,
                               const LmiInputBounds& bounds, const Eigen::Vector2d& rate_weight,
                               const RateTerminalShape* shape, double decrease_margin)
    : N_(cfg.horizon), d_(model.d), bounds_(bounds) {
  if (!(decrease_margin >= 0.0 && decrease_margin < 1.0))
    throw std::invalid_argument("LMI rate problem: the decrease margin must be in [0, 1)");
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
  if (shape) {
    if (shape->Q.rows() != 6 || shape->Q.cols() != 6 || shape->Kd.rows() != r_ || shape->Kd.cols() != r_ ||
        shape->Y1.rows() != 2 || shape->Y1.cols() != 6 || shape->Y2.rows() != 2 || shape->Y2.cols() != r_)
      throw std::invalid_argument("LMI rate problem: the terminal shape's dimensions do not match the model");
    if (!shape->Q.allFinite() || !shape->Kd.allFinite() || !shape->Y1.allFinite() || !shape->Y2.allFinite() ||
        Eigen::SelfAdjointEigenSolver<MatrixXd>(shape->Q).eigenvalues().minCoeff() <= 0.0 ||
        Eigen::SelfAdjointEigenSolver<MatrixXd>(shape->Kd).eigenvalues().minCoeff() <= 0.0)
      throw std::invalid_argument(
          "LMI rate problem: the terminal shape's Q0, Kd0 must be finite and positive definite");
    scaled_ = true;
    shape_ = *shape;
    shape_law_.Ka = shape_.Y1 * shape_.Q.inverse();
    shape_law_.K2 = shape_.Y2 * shape_.Kd.inverse() * Cd;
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
  if (!scaled_) {
    Qv_ = lp.addSymmetricMatrix(6, "Q");
    Kdv_ = lp.addSymmetricMatrix(r_, "Kd");
    Y1_ = lp.addMatrix(2, 6, "Y1");
    Y2_ = lp.addMatrix(2, r_, "Y2");
  }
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
  // scaled: lambda2 times the constant shape
  auto times = [&](const MatrixXd& m) {
    AffineMatrix a(static_cast<int>(m.rows()), static_cast<int>(m.cols()));
    for (int i = 0; i < m.rows(); ++i)
      for (int j = 0; j < m.cols(); ++j) a(i, j) = m(i, j) * l2;
    return a;
  };
  const AffineMatrix Q = scaled_ ? times(shape_.Q) : Qv_.expr(), Kd = scaled_ ? times(shape_.Kd) : Kdv_.expr();
  const AffineMatrix Y1 = scaled_ ? times(shape_.Y1) : Y1_.expr(), Y2 = scaled_ ? times(shape_.Y2) : Y2_.expr();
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
  // eq. 30 in the augmented coordinates, per vertex (E1 = Q, E2 = Kd~); scaled: certified offline.
  for (int v = 0; v < (scaled_ ? 0 : nv); ++v) {
    const int o1 = 0, o2 = 6, o3 = 6 + r_, o4 = 12 + r_, o5 = 14 + r_, o6 = 20 + r_, size = 20 + 2 * r_;
    LmiBlock& b = lp.addLmi(size, "decrease, vertex " + std::to_string(v + 1));
    // the diagonal blocks, times (1 - margin) when tightened (untouched without: bit for bit)
    const AffineMatrix Qd = decrease_margin > 0.0 ? (1.0 - decrease_margin) * Q : Q;
    const AffineMatrix Kdd = decrease_margin > 0.0 ? (1.0 - decrease_margin) * Kd : Kd;
    const AffineExpr l2d = decrease_margin > 0.0 ? (1.0 - decrease_margin) * l2 : l2;
    b.setSub(o1, o1, Qd);
    b.setSub(o2, o2, Kdd);
    b.setSub(o3, o1, MatrixXd(Aa_[v]) * Q + MatrixXd(Ba_) * Y1);
    b.setSub(o3, o2, Adra_[v] * Kd + MatrixXd(Ba_) * Y2);
    b.setSub(o3, o3, Qd);
    b.setSub(o4, o1, Rh * Y1);
    b.setSub(o4, o2, Rh * Y2);
    b.setIdentity(o4, 2, l2d);
    b.setSub(o5, o1, Qh * Q);
    b.setIdentity(o5, 6, l2d);
    b.setSub(o6, o1, Cda_ * Q);
    b.setSub(o6, o6, Kdd);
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
    if (p_term_rate_[c] >= 0 && scaled_) {  // the Schur complement of the block below, exact for lambda2 > 0
      MatrixXd S0 = MatrixXd::Zero(6 + r_, 6 + r_);
      S0.topLeftCorner(6, 6) = shape_.Q;
      S0.bottomRightCorner(r_, r_) = shape_.Kd;
      VectorXd y(6 + r_);
      y << shape_.Y1.row(c).transpose(), shape_.Y2.row(c).transpose();
      const double gamma = y.dot(S0.ldlt().solve(y));  // max |c' v|^2 on the lambda2 = 1 set
      lp.addLmi(1, "terminal rate bound " + ch).set(0, 0, lp.scalar(p_term_rate_[c]) + lp.scalar(slack_) - gamma * l2);
    } else if (p_term_rate_[c] >= 0) {  // max |c' v| on the terminal set = sqrt(c' [Y1 Y2] S^-1 [Y1 Y2]' c)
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
  if (scaled_) {
    s.Q = s.lambda2 * shape_.Q;
    s.Kd = s.lambda2 * shape_.Kd;
    s.Y1 = s.lambda2 * shape_.Y1;
    s.Y2 = s.lambda2 * shape_.Y2;
    s.law = shape_law_;  // the same law for every lambda2 > 0
    return s;
  }
  s.Q = Qv_.value(x);
  s.Kd = Kdv_.value(x);
  s.Y1 = Y1_.value(x);
  s.Y2 = Y2_.value(x);
  s.law.Ka = s.Y1 * s.Q.inverse();
  s.law.K2 = s.Y2 * s.Kd.inverse() * Cda_.leftCols(4);
  return s;
}

VectorXd LmiRateProblem::embed(const RateSolution& s) const {
  VectorXd x = VectorXd::Zero(m_dec_);
  if (N_ > 0) {
    x.segment(u_first_, 2 * N_) = s.V;
    x[lambda1_] = s.lambda1;
  }
  x[lambda2_] = s.lambda2;
  x[slack_] = s.slack;
  x[slack_travel_] = s.slack_travel;
  if (!scaled_) {
    for (int i = 0; i < 6; ++i)
      for (int j = i; j < 6; ++j) x[Qv_.index(i, j)] = s.Q(i, j);
    for (int i = 0; i < r_; ++i)
      for (int j = i; j < r_; ++j) x[Kdv_.index(i, j)] = s.Kd(i, j);
    for (int i = 0; i < 2; ++i) {
      for (int j = 0; j < 6; ++j) x[Y1_.index(i, j)] = s.Y1(i, j);
      for (int j = 0; j < r_; ++j) x[Y2_.index(i, j)] = s.Y2(i, j);
    }
  }
  return x;
}

std::vector<std::pair<double, double>> LmiRateProblem::decreaseEigenvalues(const RateSolution& s) const {
  // The block of the constructor's eq. 30, entry by entry, as a dense matrix.
  const int o1 = 0, o2 = 6, o3 = 6 + r_, o4 = 12 + r_, o5 = 14 + r_, o6 = 20 + r_, size = 20 + 2 * r_;
  const MatrixXd Qh = Qa_.cwiseSqrt(), Rh = Rv_.cwiseSqrt();
  std::vector<std::pair<double, double>> out;
  for (int v = 0; v < numVertices(); ++v) {
    MatrixXd F = MatrixXd::Zero(size, size);
    F.block(o1, o1, 6, 6) = s.Q;
    F.block(o2, o2, r_, r_) = s.Kd;
    F.block(o3, o1, 6, 6) = Aa_[v] * s.Q + Ba_ * s.Y1;
    F.block(o3, o2, 6, r_) = Adra_[v] * s.Kd + Ba_ * s.Y2;
    F.block(o3, o3, 6, 6) = s.Q;
    F.block(o4, o1, 2, 6) = Rh * s.Y1;
    F.block(o4, o2, 2, r_) = Rh * s.Y2;
    F.block(o4, o4, 2, 2) = s.lambda2 * MatrixXd::Identity(2, 2);
    F.block(o5, o1, 6, 6) = Qh * s.Q;
    F.block(o5, o5, 6, 6) = s.lambda2 * MatrixXd::Identity(6, 6);
    F.block(o6, o1, r_, 6) = Cda_ * s.Q;
    F.block(o6, o6, r_, r_) = s.Kd;
    const MatrixXd L = F.triangularView<Eigen::Lower>();
    F = L + L.transpose();
    F.diagonal() *= 0.5;
    const VectorXd ev = Eigen::SelfAdjointEigenSolver<MatrixXd>(F, Eigen::EigenvaluesOnly).eigenvalues();
    out.emplace_back(ev.minCoeff(), ev.cwiseAbs().maxCoeff());
  }
  return out;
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
