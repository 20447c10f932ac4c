#include "scv/control/lmi_controller.hpp"

#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <stdexcept>
#include <tuple>

#include "scv/common/config.hpp"
#include "scv/control/lmi_rate_problem.hpp"
#include "scv/model/lpv.hpp"

namespace scv::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using scv::sdp::AffineExpr;
using scv::sdp::AffineMatrix;
using scv::sdp::LmiBlock;
using scv::sdp::LmiProblem;
using scv::sdp::SdpEntry;
using scv::sdp::SdpProblem;
using Mat24 = Eigen::Matrix<double, 2, 4>;

double LmiInputBounds::Channel::terminal() const {
  double b = std::numeric_limits<double>::infinity();
  if (travel) b = std::min(-lo, hi);
  if (rate) b = std::min(b, 0.5 * step);
  return b;
}

LmiInputBounds::Channel LmiInputBounds::Channel::normalised(double scale) const {
  Channel n = *this;
  n.lo = std::max(lo / scale, -kMaxNormalised);
  n.hi = std::min(hi / scale, kMaxNormalised);
  n.step = std::min(step / scale, kMaxNormalised);
  return n;
}

double LmiInputBounds::minStep() const {
  double b = std::numeric_limits<double>::infinity();
  for (const auto& c : channel)
    if (c.rate) b = std::min(b, c.step);
  return b;
}

double LmiInputBounds::minTravel() const {
  double b = std::numeric_limits<double>::infinity();
  for (const auto& c : channel)
    if (c.travel) b = std::min(b, std::min(-c.lo, c.hi));
  return b;
}

LmiInputBounds lmiInputBounds(const ControllerContext& ctx) {
  LmiInputBounds b;
  const double T = ctx.model.T;
  for (int c = 0; c < 2; ++c) {
    const auto& l = ctx.limits.channel[static_cast<std::size_t>(c)];
    auto& o = b.channel[static_cast<std::size_t>(c)];
    const char* name = c == 0 ? "fin" : "cavitator";
    if (l.travel_limit) {
      o.travel = true;
      o.lo = l.travel_min_rad - ctx.model.u_trim[c];
      o.hi = l.travel_max_rad - ctx.model.u_trim[c];
      if (!(o.lo < 0.0 && o.hi > 0.0))
        throw std::invalid_argument(std::string("LMI controller: the ") + name + " trim " +
                                    std::to_string(ctx.model.u_trim[c]) + " rad is not inside its travel range [" +
                                    std::to_string(l.travel_min_rad) + ", " + std::to_string(l.travel_max_rad) + "]");
    }
    if (l.rate_limit) {
      o.rate = true;
      o.step = l.rate_max_rad_s * T;
      if (!(o.step > 0.0))
        throw std::invalid_argument(std::string("LMI controller: the ") + name + " rate bound must be > 0");
    }
  }
  return b;
}

bool LmiSolution::finite() const {
  if (!U.allFinite() || !std::isfinite(lambda1) || !std::isfinite(lambda2) || !K1.allFinite() || !K2.allFinite())
    return false;
  for (const auto& p : P)
    if (!p.allFinite()) return false;
  for (const auto& p : Pd)
    if (!p.allFinite()) return false;
  return true;
}

DelayReduction delayReduction(const scv::model::DiscreteDelayModel& model, double V) {
  // The delay reduction Pd = Cd' Pd~ Cd, K2 = K2~ Cd needs every Ad_i = Adr_i Cd.
  MatrixXd Cd = model.Cd;
  if (Cd.isZero(0.0)) {
    Cd = MatrixXd::Zero(2, 4);
    Cd(0, 0) = 1.0;
    Cd(1, 1) = -1.0 / V;
    Cd(1, 2) = 1.0;
  }
  const MatrixXd Cd_pinv = Cd.completeOrthogonalDecomposition().pseudoInverse();
  bool factors = true;
  for (const auto& Ad : model.Ad)
    if ((Ad - Ad * Cd_pinv * Cd).norm() > 1e-6 * (1.0 + Ad.norm())) factors = false;  // printed data has ~6 digits
  DelayReduction red;
  red.Cd = factors ? Cd : MatrixXd(MatrixXd::Identity(4, 4));  // full 4x4 delay variables otherwise
  for (const auto& Ad : model.Ad) red.Adr.push_back(factors ? MatrixXd(Ad * Cd_pinv) : MatrixXd(Ad));
  return red;
}

// ---------------------------------------------------------------------------------------------
LmiOnlineProblem::LmiOnlineProblem(const scv::model::DiscreteDelayModel& model, const LmiControllerConfig& cfg,
                                   double V, Eq30Form eq30, const LmiInputBounds& bounds)
    : N_(cfg.horizon),
      d_(model.d),
      vertex_lyapunov_(cfg.lyapunov == "vertex"),
      split_(eq30 == Eq30Form::kSplit),
      bounds_(bounds) {
  if (split_ && vertex_lyapunov_)
    throw std::invalid_argument(
        "LMI controller: the eq. 30 split needs lyapunov \"common\" (per-vertex S, W, D differ)");
  if (N_ < 0) throw std::invalid_argument("LMI controller: horizon must be >= 0");
  if (d_ < 1) throw std::invalid_argument("LMI controller: delay d must be >= 1 (d = " + std::to_string(d_) + ")");
  if (model.A.empty() || model.A.size() != model.Ad.size())
    throw std::invalid_argument("LMI controller: the model has no polytope vertices");
  Qbar_ = cfg.q_weights.asDiagonal();
  Rbar_ = cfg.r_weights.asDiagonal();
  A_ = model.A;
  Ad_ = model.Ad;
  B_ = model.B;
  const DelayReduction red = delayReduction(model, V);
  Cd_ = red.Cd;
  Adr_ = red.Adr;
  const int r = static_cast<int>(Cd_.rows());

  // The LMIs are written in scaled coordinates e~ = S e (S = diag(state_scale)): an equivalent
  // problem whose P~ = S^-1 P S^-1 has balanced entries, which the IPM needs (see docs/controller.md).
  S_ = cfg.state_scale;
  const Eigen::Matrix4d S = S_.asDiagonal(), Sinv = S_.cwiseInverse().asDiagonal();
  std::vector<MatrixXd> As, Ads, Adrs;
  for (int v = 0; v < numVertices(); ++v) {
    As.push_back(S * A_[v] * Sinv);
    Ads.push_back(S * Ad_[v] * Sinv);
    Adrs.push_back(S * Adr_[v]);
  }
  const MatrixXd Bs = S * B_;
  const MatrixXd Cds = Cd_ * Sinv;
  const int nv = numVertices();
  LmiProblem lp;
  if (N_ > 0) {
    u_first_ = lp.numVariables();
    for (int i = 0; i < N_; ++i) {
      lp.addScalar("du" + std::to_string(i) + "_f");
      lp.addScalar("du" + std::to_string(i) + "_c");
    }
    lambda1_ = lp.addScalar("lambda1");
  }
  lambda2_ = lp.addScalar("lambda2");
  const int nl = vertex_lyapunov_ ? nv : 1;
  for (int i = 0; i < nl; ++i) {
    Qv_.push_back(lp.addSymmetricMatrix(4, "Q" + std::to_string(i)));
    Kdv_.push_back(lp.addSymmetricMatrix(r, "Kd" + std::to_string(i)));
  }
  Y1_ = lp.addMatrix(2, 4, "Y1");
  Y2_ = lp.addMatrix(2, r, "Y2");
  has_slack_ = vertex_lyapunov_;
  if (has_slack_) {
    E1_ = lp.addMatrix(4, 4, "E1");
    E2_ = lp.addMatrix(r, r, "E2");
  }
  // the terminal bounds' slacks (before M: the split form keeps the paper's indices)
  for (int c = 0; c < 2; ++c)
    if (bounds_.channel[c].travel || bounds_.channel[c].rate) slack_[c] = lp.addScalar("s" + std::to_string(c));
  m_paper_ = lp.numVariables();
  if (split_) Mv_ = lp.addSymmetricMatrix(4 + r, "M");  // after the paper's variables: extract() is unchanged
  m_dec_ = lp.numVariables();
  // Known states as parameters: e(k), e(k-1), ..., e(k-d).
  std::vector<AffineMatrix> known;
  for (int j = 0; j <= d_; ++j) {
    AffineMatrix v(4, 1);
    for (int s = 0; s < 4; ++s)
      v(s, 0) = AffineExpr::variable(lp.addScalar("e(k-" + std::to_string(j) + ")" + std::to_string(s)));
    known.push_back(v);
  }
  // The bounds' constants as parameters (build() divides them by the normalisation).
  for (int c = 0; c < 2; ++c) {
    const auto& b = bounds_.channel[c];
    const std::string ch = std::to_string(c);
    if (b.travel && N_ > 0) {
      p_travel_h_[c] = lp.addScalar("travel_half" + ch);
      p_travel_m_[c] = lp.addScalar("travel_mid" + ch);
    }
    if (b.rate && N_ > 0) {
      p_rate_h_[c] = lp.addScalar("rate_step" + ch);
      p_prev_[c] = lp.addScalar("du_prev" + ch);
    }
    if (slack_[c] >= 0) p_term_[c] = lp.addScalar("terminal_bound_sq" + ch);
  }
  m_par_ = lp.numVariables() - m_dec_;

  const AffineExpr l2 = lp.scalar(lambda2_);
  const MatrixXd Qh = MatrixXd(cfg.q_weights.cwiseSqrt().asDiagonal()) * Sinv;
  const MatrixXd Rh = cfg.r_weights.cwiseSqrt().asDiagonal();
  auto uMove = [&](int i) {
    AffineMatrix u(2, 1);
    u(0, 0) = lp.scalar(u_first_ + 2 * i);
    u(1, 0) = lp.scalar(u_first_ + 2 * i + 1);
    return u;
  };

  // eq. 27 and eq. 28 per vertex: predictions along one vertex.
  for (int v = 0; v < nv; ++v) {
    std::map<int, AffineMatrix> x;  // time offset i -> e(k+i)
    for (int j = 0; j <= d_; ++j) x[-j] = known[j];
    for (int i = 0; i < N_; ++i) x[i + 1] = As[v] * x[i] + Ads[v] * x[i - d_] + Bs * uMove(i);
    const int lq = vertex_lyapunov_ ? v : 0;
    if (N_ > 0) {
      const int size = 1 + 4 * (N_ - 1) + 2 * N_;
      LmiBlock& b = lp.addLmi(size, "eq27 stage cost, vertex " + std::to_string(v + 1));
      b.set(0, 0, lp.scalar(lambda1_));
      int row = 1;
      for (int i = 1; i <= N_ - 1; ++i, row += 4) b.setSub(row, 0, Qh * x[i]);
      for (int i = 0; i < N_; ++i, row += 2) b.setSub(row, 0, Rh * uMove(i));
      b.setIdentity(1, size - 1);
    }
    if (N_ > 0 || v < nl) {  // with N = 0 the terminal bound does not depend on the vertex
      const int size = 1 + 4 + r * d_;
      LmiBlock& b = lp.addLmi(size, "eq28 terminal bound, vertex " + std::to_string(v + 1));
      b.set(0, 0, 1.0);
      b.setSub(1, 0, x[N_]);
      b.setSub(1, 1, Qv_[lq].expr());
      for (int j = 1; j <= d_; ++j) {
        const int row = 5 + r * (j - 1);
        b.setSub(row, 0, Cds * x[N_ - j]);
        b.setSub(row, row, Kdv_[lq].expr());
      }
    }
  }
  // eq. 30 split (choice 18): with E1 = Q, E2 = Kd~ only G_i depends on the vertex, so the four
  // blocks [S, G_i', W'; G_i, Q, 0; W, 0, D] >= 0 are, by Schur complements on blkdiag(Q, D),
  // S - G_i' Q^+ G_i - W' D^+ W >= 0 (with range conditions); M separates the two terms:
  // [S - M, W'; W, D] >= 0 (once) and [M, G_i'; G_i, Q] >= 0 (per vertex). Their sum, padded with
  // zeros, is the paper's block, so every point of the split is feasible for the paper's LMIs; and
  // M = S - W' D^+ W makes every paper-feasible point feasible for the split.
  if (split_) {
    const AffineMatrix Q = Qv_[0].expr(), Kd = Kdv_[0].expr(), M = Mv_.expr();
    const int nS = 4 + r;
    AffineMatrix S(nS, nS);
    for (int i = 0; i < 4; ++i)
      for (int j = 0; j < 4; ++j) S(i, j) = Q(i, j);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < r; ++j) S(4 + i, 4 + j) = Kd(i, j);
    {
      const int o4 = nS, o5 = nS + 2, o6 = nS + 6, size = nS + 6 + r;
      LmiBlock& b = lp.addLmi(size, "eq30 split: S - M, W, D (all vertices)");
      b.setSub(0, 0, S - M);
      b.setSub(o4, 0, Rh * Y1_.expr());
      b.setSub(o4, 4, Rh * Y2_.expr());
      b.setIdentity(o4, 2, l2);
      b.setSub(o5, 0, Qh * Q);
      b.setIdentity(o5, 4, l2);
      b.setSub(o6, 0, Cds * Q);
      b.setSub(o6, o6, Kd);
    }
    for (int v = 0; v < nv; ++v) {
      LmiBlock& b = lp.addLmi(nS + 4, "eq30 split: M, G, Q, vertex " + std::to_string(v + 1));
      b.setSub(0, 0, M);
      b.setSub(nS, 0, As[v] * Q + Bs * Y1_.expr());
      b.setSub(nS, 4, Adrs[v] * Kd + Bs * Y2_.expr());
      b.setSub(nS, nS, Q);
    }
  }
  // eq. 30 per vertex: Lyapunov-Krasovskii decrease under the terminal law (see header).
  for (int v = 0; v < nv && !split_; ++v) {
    const int lq = vertex_lyapunov_ ? v : 0;
    const AffineMatrix Q = Qv_[lq].expr(), Kd = Kdv_[lq].expr();
    const AffineMatrix E1 = has_slack_ ? E1_.expr() : Q;
    const AffineMatrix E2 = has_slack_ ? E2_.expr() : Kd;
    const int o1 = 0, o2 = 4, o3 = 4 + r, o4 = 8 + r, o5 = 10 + r, o6 = 14 + r, size = 14 + 2 * r;
    LmiBlock& b = lp.addLmi(size, "eq30 decrease, vertex " + std::to_string(v + 1));
    b.setSub(o1, o1, has_slack_ ? E1 + E1.transpose() - Q : Q);
    b.setSub(o2, o2, has_slack_ ? E2 + E2.transpose() - Kd : Kd);
    b.setSub(o3, o1, As[v] * E1 + Bs * Y1_.expr());
    b.setSub(o3, o2, Adrs[v] * E2 + Bs * Y2_.expr());
    b.setSub(o3, o3, Q);
    b.setSub(o4, o1, Rh * Y1_.expr());
    b.setSub(o4, o2, Rh * Y2_.expr());
    b.setIdentity(o4, 2, l2);
    b.setSub(o5, o1, Qh * E1);
    b.setIdentity(o5, 4, l2);
    b.setSub(o6, o1, Cds * E1);
    b.setSub(o6, o6, Kd);
  }
  // Actuator bounds (docs/constrained.md). |a| <= h as [h, a; a, h] >= 0, for every free move: travel
  // |du_j - mid| <= half, rate |du_j - du_{j-1}| <= step with du_{-1} the previous command.
  for (int c = 0; c < 2; ++c) {
    const std::string ch = c == 0 ? "fin" : "cavitator";
    for (int j = 0; j < N_; ++j) {
      const AffineExpr du = lp.scalar(u_first_ + 2 * j + c);
      if (p_travel_h_[c] >= 0) {
        LmiBlock& b = lp.addLmi(2, "travel " + ch + ", move " + std::to_string(j));
        b.set(0, 0, lp.scalar(p_travel_h_[c]));
        b.set(1, 1, lp.scalar(p_travel_h_[c]));
        b.set(0, 1, du - lp.scalar(p_travel_m_[c]));
      }
      if (p_rate_h_[c] >= 0) {
        LmiBlock& b = lp.addLmi(2, "rate " + ch + ", move " + std::to_string(j));
        b.set(0, 0, lp.scalar(p_rate_h_[c]));
        b.set(1, 1, lp.scalar(p_rate_h_[c]));
        b.set(0, 1, du - (j == 0 ? lp.scalar(p_prev_[c]) : lp.scalar(u_first_ + 2 * (j - 1) + c)));
      }
    }
    if (slack_[c] < 0) continue;
    // The terminal law's bound on the terminal set {zeta' S^-1 zeta <= 1}, S = blkdiag(Q, Kd~),
    // zeta = (e, Cd e(-d)): max |c' [K1 K2~] zeta| = sqrt(c' [Y1 Y2] S^-1 [Y1 Y2]' c) <= b, relaxed by s.
    const int lq = 0;  // common Lyapunov (vertex: the first vertex's set, see docs/constrained.md)
    const AffineMatrix Q = Qv_[lq].expr(), Kd = Kdv_[lq].expr();
    LmiBlock& b = lp.addLmi(1 + 4 + r, "terminal law bound " + ch);
    b.set(0, 0, lp.scalar(p_term_[c]) + lp.scalar(slack_[c]));
    const AffineMatrix Y1 = Y1_.expr(), Y2 = Y2_.expr();
    for (int k = 0; k < 4; ++k) b.set(0, 1 + k, Y1(c, k));
    for (int k = 0; k < r; ++k) b.set(0, 5 + k, Y2(c, k));
    b.setSub(1, 1, Q);
    b.setSub(5, 5, Kd);
    LmiBlock& nonneg = lp.addLmi(1, "slack " + ch + " >= 0");
    nonneg.set(0, 0, lp.scalar(slack_[c]));
    lp.addObjective(cfg.slack_weight * lp.scalar(slack_[c]));
  }
  if (N_ > 0) lp.addObjective(lp.scalar(lambda1_));
  lp.addObjective(l2);
  sdp_ = scv::sdp::ParametricSdp(lp.toSdp(), m_dec_);
}

SdpProblem LmiOnlineProblem::build(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                                   const Eigen::Vector2d& du_prev, double scale) const {
  if (static_cast<int>(past.size()) < d_) throw std::invalid_argument("LmiOnlineProblem::build: need d past states");
  if (!(scale > 0.0) || !std::isfinite(scale))
    throw std::invalid_argument("LmiOnlineProblem::build: scale must be > 0");
  VectorXd theta(m_par_);
  theta.segment<4>(0) = S_.cwiseProduct(e0);
  for (int j = 1; j <= d_; ++j) theta.segment<4>(4 * j) = S_.cwiseProduct(past[j - 1]);
  for (int c = 0; c < 2; ++c) {
    const auto b = bounds_.channel[c].normalised(scale);
    if (p_travel_h_[c] >= 0) {
      theta[p_travel_h_[c] - m_dec_] = 0.5 * (b.hi - b.lo);
      theta[p_travel_m_[c] - m_dec_] = 0.5 * (b.hi + b.lo);
    }
    if (p_rate_h_[c] >= 0) {
      theta[p_rate_h_[c] - m_dec_] = b.step;
      theta[p_prev_[c] - m_dec_] = du_prev[c] / scale;
    }
    if (p_term_[c] >= 0) {
      const double t = b.terminal();
      theta[p_term_[c] - m_dec_] = t * t;
    }
  }
  return sdp_.build(theta);
}

LmiSolution LmiOnlineProblem::extract(const VectorXd& x) const {
  LmiSolution s;
  s.U = N_ > 0 ? VectorXd(x.segment(u_first_, 2 * N_)) : VectorXd();
  s.lambda1 = N_ > 0 ? x[lambda1_] : 0.0;
  s.lambda2 = x[lambda2_];
  // back from scaled coordinates: Q = S^-1 Q~ S^-1, P = S P~ S, K1 = K1~ S; Kd, Pd~ are unchanged.
  const Eigen::Matrix4d S = S_.asDiagonal(), Sinv = S_.cwiseInverse().asDiagonal();
  for (size_t i = 0; i < Qv_.size(); ++i) {
    const Eigen::Matrix4d Qs = Qv_[i].value(x);
    s.Q.push_back(Sinv * Qs * Sinv);
    s.Kd.push_back(Kdv_[i].value(x));
    s.P.push_back(s.lambda2 * S * Qs.inverse() * S);
    s.Pd.push_back(s.lambda2 * s.Kd.back().inverse());
  }
  const MatrixXd E1 = has_slack_ ? E1_.value(x) : Qv_[0].value(x);
  const MatrixXd E2 = has_slack_ ? E2_.value(x) : s.Kd[0];
  s.K1 = Y1_.value(x) * E1.inverse() * S;
  s.K2 = Y2_.value(x) * E2.inverse() * Cd_;
  return s;
}

double LmiOnlineProblem::normalization(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past) const {
  double s = S_.cwiseProduct(e0).norm();
  for (int j = 0; j < d_ && j < static_cast<int>(past.size()); ++j) s = std::max(s, S_.cwiseProduct(past[j]).norm());
  // A zero history has the trivial optimum 0; tiny or non-finite scales are not divided by.
  return std::isfinite(s) && s > 1e-150 ? s : 1.0;
}

VectorXd LmiOnlineProblem::scaleSolution(const VectorXd& x, double s) const {
  VectorXd y = (s * s) * x;
  if (N_ > 0) y.segment(u_first_, 2 * N_) = s * x.segment(u_first_, 2 * N_);
  return y;
}

VectorXd LmiOnlineProblem::recessionDirection(const VectorXd& x) const {
  if (x.size() != m_dec_)
    throw std::invalid_argument("LmiOnlineProblem::recessionDirection: x has " + std::to_string(x.size()) +
                                " entries, the problem " + std::to_string(m_dec_));
  VectorXd d = x;
  if (N_ > 0) d.segment(u_first_, 2 * N_).setZero();
  return d;
}

Eigen::Vector2d LmiOnlineProblem::slack(const VectorXd& x) const {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (int c = 0; c < 2; ++c)
    if (slack_[c] >= 0) s[c] = x[slack_[c]];
  return s;
}

SdpProblem LmiOnlineProblem::buildTieBreak(const SdpProblem& online, double weight) const {
  if (!(weight > 0.0) || !std::isfinite(weight))
    throw std::invalid_argument("LmiOnlineProblem::buildTieBreak: weight must be finite and > 0");
  SdpProblem p = online;
  const int m = m_dec_, t = m;  // t: the new last variable
  p.c = VectorXd::Zero(m + 1);
  p.c.head(m) = online.c;
  p.c[t] = weight;
  p.F.resize(m + 2);
  // v: the unknowns the law is made of (K1 = Y1 E1^-1, K2 = Y2 E2^-1 Cd); off-diagonal entries of
  // symmetric unknowns weighted sqrt(2) so that |v| is the Frobenius norm.
  std::vector<std::pair<int, double>> v;
  auto addSym = [&](const scv::sdp::SymMatrixVar& S) {
    for (int r = 0; r < S.n; ++r)
      for (int c = r; c < S.n; ++c) v.push_back({S.index(r, c), r == c ? 1.0 : std::sqrt(2.0)});
  };
  auto addMat = [&](const scv::sdp::MatrixVar& M) {
    for (int r = 0; r < M.rows; ++r)
      for (int c = 0; c < M.cols; ++c) v.push_back({M.index(r, c), 1.0});
  };
  for (const auto& q : Qv_) addSym(q);
  for (const auto& k : Kdv_) addSym(k);
  addMat(Y1_);
  addMat(Y2_);
  if (has_slack_) {
    addMat(E1_);
    addMat(E2_);
  }
  // [t, v'; v, lambda2 I] >= 0  <=>  t >= |v|^2 / lambda2 (lambda2 > 0 at every feasible point)
  const int schur = p.numBlocks();
  p.block_sizes.push_back(1 + static_cast<int>(v.size()));
  p.F[t + 1].push_back({schur, 0, 0, 1.0});
  for (size_t k = 0; k < v.size(); ++k) {
    const int row = static_cast<int>(k) + 1;
    p.F[v[k].first + 1].push_back({schur, 0, row, v[k].second});
    p.F[lambda2_ + 1].push_back({schur, row, row, 1.0});
  }
  return p;
}

std::vector<Eigen::Vector4d> LmiOnlineProblem::predict(int v, const VectorXd& U, const Eigen::Vector4d& e0,
                                                       const std::vector<Eigen::Vector4d>& past) const {
  std::map<int, Eigen::Vector4d> x;
  x[0] = e0;
  for (int j = 1; j <= d_; ++j) x[-j] = past[j - 1];
  std::vector<Eigen::Vector4d> out;
  for (int i = 0; i < N_; ++i) {
    x[i + 1] = A_[v] * x[i] + Ad_[v] * x[i - d_] + B_ * U.segment<2>(2 * i);
    out.push_back(x[i + 1]);
  }
  return out;
}

LmiOnlineProblem::Certificate LmiOnlineProblem::certify(const LmiSolution& s, const Eigen::Vector4d& e0,
                                                        const std::vector<Eigen::Vector4d>& past,
                                                        const Eigen::Vector2d& du_prev) const {
  Certificate c;
  c.stage_cost_margin = c.terminal_margin = std::numeric_limits<double>::infinity();
  c.decrease_max_eig = -std::numeric_limits<double>::infinity();
  const int r = static_cast<int>(Cd_.rows());
  // K2 = K2~ Cd: recover K2~ (Cd has full row rank).
  const MatrixXd K2r = s.K2 * Cd_.completeOrthogonalDecomposition().pseudoInverse();
  for (int v = 0; v < numVertices(); ++v) {
    const int lq = vertex_lyapunov_ ? v : 0;
    const Eigen::Matrix4d& P = s.P[lq];
    const MatrixXd& Pd = s.Pd[lq];
    std::map<int, Eigen::Vector4d> x;
    x[0] = e0;
    for (int j = 1; j <= d_; ++j) x[-j] = past[j - 1];
    const std::vector<Eigen::Vector4d> pred = predict(v, s.U, e0, past);
    for (int i = 1; i <= N_; ++i) x[i] = pred[i - 1];
    if (N_ > 0) {
      double stage = 0.0;
      for (int i = 1; i <= N_ - 1; ++i) stage += x[i].dot(Qbar_ * x[i]);
      for (int i = 0; i < N_; ++i) stage += s.U.segment<2>(2 * i).dot(Rbar_ * s.U.segment<2>(2 * i));
      c.stage_cost_margin = std::min(c.stage_cost_margin, s.lambda1 - stage);
    }
    double V = x[N_].dot(P * x[N_]);
    for (int j = 1; j <= d_; ++j) {
      const VectorXd xi = Cd_ * x[N_ - j];
      V += xi.dot(Pd * xi);
    }
    c.terminal_margin = std::min(c.terminal_margin, s.lambda2 - V);
    // Delta V + |e|^2_Qbar + |du|^2_Rbar <= 0 for all (e, xi_d) under du = K1 e + K2~ xi_d:
    // M = [Acl Adcl]' P [Acl Adcl] + [K1 K2~]' Rbar [K1 K2~] + diag(Qbar + Cd' Pd Cd - P, -Pd)
    MatrixXd Acl(4, 4 + r);
    Acl << A_[v] + B_ * s.K1, Adr_[v] + B_ * K2r;
    MatrixXd K(2, 4 + r);
    K << s.K1, K2r;
    MatrixXd M = Acl.transpose() * P * Acl + K.transpose() * Rbar_ * K;
    M.topLeftCorner(4, 4) += Qbar_ + Cd_.transpose() * Pd * Cd_ - P;
    M.bottomRightCorner(r, r) -= Pd;
    M = 0.5 * (M + M.transpose()).eval();
    const double emax = Eigen::SelfAdjointEigenSolver<MatrixXd>(M, Eigen::EigenvaluesOnly).eigenvalues().maxCoeff();
    c.decrease_max_eig = std::max(c.decrease_max_eig, emax);
    c.decrease_scale = std::max(c.decrease_scale, P.norm() + Pd.norm() + Qbar_.norm() + K.squaredNorm() * Rbar_.norm());
  }
  if (N_ == 0) c.stage_cost_margin = 0.0;
  // The bounds, from the moves and the recovered law alone.
  for (int ch = 0; ch < 2; ++ch) {
    const auto& b = bounds_.channel[ch];
    for (int j = 0; j < N_; ++j) {
      const double du = s.U[2 * j + ch], prev = j == 0 ? du_prev[ch] : s.U[2 * (j - 1) + ch];
      if (b.travel) c.move_bound_margin = std::min({c.move_bound_margin, du - b.lo, b.hi - du});
      if (b.rate) c.move_bound_margin = std::min(c.move_bound_margin, b.step - std::fabs(du - prev));
    }
    if (!(b.travel || b.rate)) continue;
    // max over zeta' blkdiag(Q, Kd~)^-1 zeta <= 1 of |c' [K1 K2~] zeta| = |blkdiag(Q, Kd~)^1/2 [K1 K2~]' c|
    MatrixXd S = MatrixXd::Zero(4 + r, 4 + r);
    S.topLeftCorner(4, 4) = s.Q[0];
    S.bottomRightCorner(r, r) = s.Kd[0];
    VectorXd k(4 + r);
    k << s.K1.row(ch).transpose(), K2r.row(ch).transpose();
    c.terminal_bound_margin = std::min(c.terminal_bound_margin, b.terminal() - std::sqrt(std::max(0.0, k.dot(S * k))));
  }
  return c;
}

// ---------------------------------------------------------------------------------------------
namespace {

bool tieBroken(LmiController::Kind kind, const LmiControllerConfig& cfg) {
  return kind != LmiController::Kind::kFcv && cfg.tie_break == "min-norm";
}

// A result whose point the controller applies: near_optimal points are primal feasible (the
// certificates hold); only their cost is approximate.
bool usable(const scv::sdp::SolverResult& r) {
  return r.status == scv::sdp::SolverStatus::kOptimal || r.status == scv::sdp::SolverStatus::kNearOptimal;
}

// A terminal bound b relaxed by the slack s (b^2 + s): the interior point's slack is never exactly
// 0, so relaxed when the bound grows by more than 0.1 %.
bool boundRelaxed(double s, double b) { return std::isfinite(b) && s > 2e-3 * b * b; }

std::string scientific(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3e", v);
  return buf;
}

}  // namespace

LmiController::LmiController(Kind kind, const ControllerContext& ctx, const LmiControllerConfig& cfg)
    : kind_(kind), ctx_(ctx), cfg_(cfg) {
  if (kind_ != Kind::kFcv) cfg_.horizon = 0;
  // The actuator bounds of the scenario (ctx.limits), in the LMIs unless switched off.
  if (cfg_.constraints != "off") bounds_ = lmiInputBounds(ctx_);
  if (cfg_.polytope_scale <= 0.0)  // auto
    cfg_.polytope_scale = bounds_.any() ? LmiControllerConfig::kBoundedPolytopeScale : 1.0;
  if (cfg_.polytope_scale != 1.0) {
    // the design polytope: the model's ranges scaled (the plant and the bench keep theirs)
    scv::model::VehicleParams p = ctx_.params;
    p.pi1_min *= cfg_.polytope_scale;
    p.pi1_max *= cfg_.polytope_scale;
    p.pi3_min *= cfg_.polytope_scale;
    p.pi3_max *= cfg_.polytope_scale;
    const scv::model::Vec2 trim = ctx_.model.u_trim;
    ctx_.model = scv::model::discretize(scv::model::buildLpvModel(p), ctx_.model.T, ctx_.model.method);
    ctx_.model.u_trim = trim;
  }
  // With a rate limit the bounds are certified in rate form (lmi_rate_problem.hpp).
  if (cfg_.terminal == "scaled") {
    if (!(bounds_.channel[0].rate || bounds_.channel[1].rate))
      throw std::invalid_argument(
          "mpc.lmi.terminal: scaled is a variant of the rate form, which needs a rate limit in the scenario's actuator "
          "section (and mpc.lmi.constraints not off)");
    if (kind_ == Kind::kOrdinary)
      throw std::invalid_argument(
          "mpc.lmi.terminal: scaled fixes the terminal law, which is all lmi-ordinary solves for (use sfc)");
  } else if (cfg_.terminal != "online") {
    throw std::invalid_argument("mpc.lmi.terminal: '" + cfg_.terminal + "' is not online or scaled");
  }
  if (bounds_.channel[0].rate || bounds_.channel[1].rate)
    rate_problem_ = std::make_unique<LmiRateProblem>(ctx_.model, cfg_, ctx_.V, bounds_, cfg_.rate_weights);
  problem_ = std::make_unique<LmiOnlineProblem>(ctx_.model, cfg_, ctx_.V, LmiOnlineProblem::Eq30Form::kPaper, bounds_);
  // The online solve of lmi-fcv may use the exact eq. 30 split (choice 18); lastSdp() stays the
  // paper's. The rate form solves its own problem.
  if (kind_ == Kind::kFcv && cfg_.eq30_split && cfg_.lyapunov == "common" && !rate_problem_)
    split_problem_ =
        std::make_unique<LmiOnlineProblem>(ctx_.model, cfg_, ctx_.V, LmiOnlineProblem::Eq30Form::kSplit, bounds_);
  scv::sdp::SolverOptions so;
  so.max_iterations = cfg_.max_iterations;
  so.gap_tolerance = cfg_.gap_tolerance;
  so.feasibility_tolerance = cfg_.gap_tolerance;
  // The controller uses the primal point only (its feasibility is checked to gap_tolerance); the
  // dual residual of these problems stalls near 1e-6 (see ipm_solver.hpp).
  so.dual_feasibility_tolerance = std::max(cfg_.gap_tolerance, 1e-5);
  // Warm start: the first iterate within kWarmCheckpointGap of the optimum (relative gap and primal
  // residual) is kept as the next step's starting point; later iterates are too close to the
  // boundary of the old problem to move well in the new one (measured: performance.md).
  // Only lmi-fcv warm-starts: lmi-ordinary applies the recovered K1, K2, which are not unique at
  // its optimum, and a warm-started solve ends elsewhere on the optimal face (same cost to 1e-8,
  // moves 30 % apart), so it would change that controller's behaviour (docs/controller.md, 15).
  warm_enabled_ = cfg_.warm_start && kind_ == Kind::kFcv;
  so.checkpoint_gap = warm_enabled_ ? kWarmCheckpointGap : 0.0;
  if (warm_enabled_) {
    // A warm start from the previous step's checkpoint is far from the new problem's central path
    // in the transient (short first steps): Mehrotra's cubic centring rule then drives sigma to ~0
    // too early, the linear one keeps the iterate centred; and the end-game's dual-residual stalls
    // are cut after 2 non-improving iterations (their best point is what they return anyway).
    // Measured on the 1 m step, N = 3: iterations p50 / p99 / max 6 / 19 / 22 -> 3 / 16 / 16
    // (docs/performance.md "IPM iterations"; choice 15).
    so.sigma_exponent = 1.0;
    so.stall_iterations = 2;
  }
  so.max_step_fraction = 0.99;
  // The exact arrow presolve: eq. 27's blocks 15x15 -> 8x8 at N = 3, larger ones at larger N
  // (docs/controller.md choice 17; measured in docs/performance.md "LMI controller / SDP solver").
  so.compress_arrows = true;
  so.result_matrices = false;  // the controller uses x and the checkpoint only
  so.lanes = cfg_.lanes == "off"        ? scv::sdp::SolverOptions::Lanes::kOff
             : cfg_.lanes == "portable" ? scv::sdp::SolverOptions::Lanes::kPortable
                                        : scv::sdp::SolverOptions::Lanes::kAuto;
  solver_ = scv::sdp::IpmSolver(so);
  // The offline design and the first online problem of the form that is solved.
  if (rate_problem_)
    designRate();
  else
    designPaper();
  reset();
}

LmiController::~LmiController() = default;

void LmiController::designPaper() {
  const LmiOnlineProblem& solved = solvedProblem();
  // Offline design: the N = 0 problem at a constant error history e = sfc_design_error. It gives
  // sfc its fixed law and every controller a certified fallback law before its first online solve.
  LmiControllerConfig off = cfg_;
  off.horizon = 0;
  const LmiOnlineProblem design(ctx_.model, off, ctx_.V, LmiOnlineProblem::Eq30Form::kPaper, bounds_);
  const std::vector<Eigen::Vector4d> past(design.delay(), cfg_.sfc_design_error);
  // With the tie-break (choice 16) the design is the tie-broken problem: one law, not the IPM's pick.
  const scv::sdp::SdpProblem sdp =
      cfg_.tie_break == "min-norm"
          ? design.buildTieBreak(design.build(cfg_.sfc_design_error, past), cfg_.tie_break_weight)
          : design.build(cfg_.sfc_design_error, past);
  scv::sdp::IpmSolver offline(solver_.options());
  offline.options().max_iterations = std::max(cfg_.max_iterations, 100);
  const scv::sdp::SolverResult res = offline.solve(sdp);
  if (usable(res)) {
    const LmiSolution s = design.extract(res.x);
    if (s.finite()) {
      has_offline_ = true;
      K1o_ = s.K1;
      K2o_ = s.K2;
      offline_relaxed_ = relaxed(design, res.x);
    }
  }
  if (kind_ == Kind::kSfc) last_result_ = res;
  // The first online step starts from the online problem solved here for the design error history
  // (normalised like every step): the 1 m step's initial state by default.
  if (warm_enabled_) {
    const double sigma = solved.normalization(cfg_.sfc_design_error, past);
    const std::vector<Eigen::Vector4d> past_n(solved.delay(), cfg_.sfc_design_error / sigma);
    // Solved by the online solver itself: its cache (the prepared structure, the workspace) is
    // then built here, not in the first online step, which in real time is the first 1 m step's
    // move and has the tightest window (measured: performance.md "Bench (DDS)"). The cache's
    // results are bitwise those of a fresh solver, so nothing else changes.
    const int max_iterations = solver_.options().max_iterations;
    solver_.options().max_iterations = std::max(cfg_.max_iterations, 100);
    const scv::sdp::SolverResult r0 =
        solver_.solve(solved.build(cfg_.sfc_design_error / sigma, past_n, Eigen::Vector2d::Zero(), sigma));
    solver_.options().max_iterations = max_iterations;
    if (r0.checkpoint.x.size() > 0) {
      initial_warm_ = r0.checkpoint;
      have_initial_warm_ = true;
    }
  }
}

// The rate form's offline design (the N = 0 problem at the design error history, the previous
// input at trim) and its first online problem, solved here for the warm start and the solver's
// cache as in the paper's form.
void LmiController::designRate() {
  LmiControllerConfig off = cfg_;
  off.horizon = 0;
  const LmiRateProblem design(ctx_.model, off, ctx_.V, bounds_, cfg_.rate_weights);
  const std::vector<Eigen::Vector4d> past(design.delay(), cfg_.sfc_design_error);
  scv::sdp::IpmSolver offline(solver_.options());
  offline.options().max_iterations = std::max(cfg_.max_iterations, 100);
  offline.options().checkpoint_gap = 0.0;
  has_offline_ = false;
  offline_relaxed_ = false;
  const scv::sdp::SolverResult res = offline.solve(design.build(cfg_.sfc_design_error, past, Eigen::Vector2d::Zero()));
  if (usable(res)) {
    const RateSolution s = design.extract(res.x);
    if (s.finite()) {
      has_offline_ = true;
      Kao_ = s.law.Ka;
      K2o_ = s.law.K2;
      offline_relaxed_ = rateRelaxed(s);
    }
  }
  if (kind_ == Kind::kSfc) last_result_ = res;
  if (cfg_.terminal == "scaled") {
    // The scaled terminal set: the shape (Q, Kd~, Y1, Y2) / lambda2 of the N = 0 design at
    // terminal_design_error with eq. 30 tightened (the untightened optimum is on eq. 30's boundary,
    // lambda_min(F_i) ~ -1e-16 ||F_i||: not certifiable), times the online lambda2. Its decrease
    // LMIs are certified here, once, by direct eigenvalue computation: the online problem no longer
    // contains them.
    const LmiRateProblem shaped(ctx_.model, off, ctx_.V, bounds_, cfg_.rate_weights, nullptr, kShapeDesignMargin);
    const std::vector<Eigen::Vector4d> past_t(shaped.delay(), cfg_.terminal_design_error);
    const scv::sdp::SolverResult rt =
        offline.solve(shaped.build(cfg_.terminal_design_error, past_t, Eigen::Vector2d::Zero()));
    const RateSolution t = usable(rt) ? shaped.extract(rt.x) : RateSolution();
    if (!usable(rt) || !t.finite() || !(t.lambda2 > 0.0))
      throw std::invalid_argument(
          "mpc.lmi.terminal: scaled: the offline design (N = 0 at terminal_design_error) failed (" +
          std::string(scv::sdp::toString(rt.status)) + "): no terminal set to scale");
    const RateTerminalShape shape = RateTerminalShape::of(t);
    RateSolution unit = t;
    unit.lambda2 = 1.0;
    unit.Q = shape.Q;
    unit.Kd = shape.Kd;
    unit.Y1 = shape.Y1;
    unit.Y2 = shape.Y2;
    shape_margin_ = std::numeric_limits<double>::infinity();
    for (const auto& [lmin, norm] : shaped.decreaseEigenvalues(unit))
      shape_margin_ = std::min(shape_margin_, norm > 0.0 ? lmin / norm : -1.0);
    if (!(shape_margin_ >= kShapeTolerance))
      throw std::invalid_argument(
          "mpc.lmi.terminal: scaled: the offline design does not satisfy the decrease LMIs strictly "
          "(min lambda_min(F_i) / ||F_i|| = " +
          scientific(shape_margin_) + ", needs >= 1e-12)");
    rate_problem_ = std::make_unique<LmiRateProblem>(ctx_.model, cfg_, ctx_.V, bounds_, cfg_.rate_weights, &shape);
  }
  have_initial_warm_ = false;
  if (warm_enabled_) {
    const LmiRateProblem& rp = *rate_problem_;
    const double sigma = rp.normalization(cfg_.sfc_design_error, past, Eigen::Vector2d::Zero());
    const std::vector<Eigen::Vector4d> past_n(rp.delay(), cfg_.sfc_design_error / sigma);
    const int max_iterations = solver_.options().max_iterations;
    solver_.options().max_iterations = std::max(cfg_.max_iterations, 100);
    const scv::sdp::SolverResult r0 =
        solver_.solve(rp.build(cfg_.sfc_design_error / sigma, past_n, Eigen::Vector2d::Zero(), sigma));
    solver_.options().max_iterations = max_iterations;
    if (r0.checkpoint.x.size() > 0) {
      initial_warm_ = r0.checkpoint;
      have_initial_warm_ = true;
    }
  }
}

bool LmiController::rateRelaxed(const RateSolution& s) const {
  return boundRelaxed(s.slack, bounds_.minStep()) || boundRelaxed(s.slack_travel, bounds_.minTravel());
}

bool LmiController::solveWarm(const scv::sdp::SdpProblem& normalised, bool warm,
                              const std::function<double()>& budget_left) {
  scv::sdp::SolverOptions& so = solver_.options();
  so.time_budget_ms = budget_left();
  last_result_ = solver_.solve(normalised, warm ? &warm_ : nullptr);
  int iterations = last_result_.iterations;
  scv::sdp::PhaseTimings timings = last_result_.timings;
  // A warm start that fails (the state jumped) is retried from the cold start, time permitting.
  const bool warm_failed =
      warm && !usable(last_result_) && last_result_.status != scv::sdp::SolverStatus::kTimeBudgetExceeded;
  if (warm_failed) {
    so.time_budget_ms = budget_left();
    last_result_ = solver_.solve(normalised);
    iterations += last_result_.iterations;
    timings += last_result_.timings;
  }
  last_result_.iterations = iterations;
  last_result_.timings = timings;
  // A solve cut by the time budget before its checkpoint keeps the previous one (unless that
  // one has just failed): the restoration (recessionDirection) makes it a feasible start for
  // later data too, while a cold start needs ~20 iterations and times out again, step after
  // step (measured: docs/performance.md "Timeouts keep the warm start"). After a failure
  // without a checkpoint the warm start is dropped.
  const bool keep_warm = last_result_.status == scv::sdp::SolverStatus::kTimeBudgetExceeded && !warm_failed;
  if (warm_enabled_) {
    if (last_result_.checkpoint.x.size() > 0) {
      warm_ = last_result_.checkpoint;
      have_warm_ = true;
    } else if (!keep_warm) {
      have_warm_ = false;
    }
  }
  return keep_warm;
}

Eigen::Vector2d LmiController::stepRate(const Eigen::Vector4d& e, const std::vector<Eigen::Vector4d>& past,
                                        double budget_ms, const std::function<double()>& elapsed, ControlOutput& out,
                                        ControllerStatus& status) {
  const LmiRateProblem& rp = *rate_problem_;
  const Eigen::Vector4d& ed = past.back();
  const Eigen::Vector2d du_prev = last_u_ - ctx_.model.u_trim;
  Vec6 xa;
  xa << e, du_prev;
  if (kind_ == Kind::kSfc) {
    if (!has_offline_) {
      status = ControllerStatus::kFallback;
      return du_prev;
    }
    if (offline_relaxed_) status = ControllerStatus::kRelaxed;
    return du_prev + Kao_ * xa + K2o_ * ed;
  }
  bool solved = false, keep_warm = false;
  Eigen::Vector2d du = du_prev;
  try {
    const double sigma = rp.normalization(e, past, du_prev);
    std::vector<Eigen::Vector4d> past_n = past;
    for (auto& p : past_n) p /= sigma;
    const scv::sdp::SdpProblem normalised = rp.build(e / sigma, past_n, du_prev / sigma, sigma);
    scv::sdp::SolverOptions& so = solver_.options();
    auto budgetLeft = [&]() { return budget_ms > 0.0 ? std::max(1e-3, budget_ms - elapsed()) : 0.0; };
    so.gap_offset = 1.0 / (sigma * sigma);
    // the warm point as it is (no restoration ray: see the paper form's step above)
    const bool warm = warm_enabled_ && have_warm_ && warm_.x.size() == rp.numDecisionVariables();
    if (warm) warm_.ray = Eigen::VectorXd();
    keep_warm = solveWarm(normalised, warm, budgetLeft);
    last_result_.x = rp.scaleSolution(last_result_.x, sigma);
    last_result_.primal_objective *= sigma * sigma;
    last_result_.dual_objective *= sigma * sigma;
    out.iterations = last_result_.iterations;
    if (usable(last_result_)) {
      const RateSolution s = rp.extract(last_result_.x);
      const Eigen::Vector2d v = kind_ == Kind::kFcv ? Eigen::Vector2d(s.V.head<2>()) : s.law.move(e, du_prev, ed);
      if (s.finite() && v.allFinite()) {
        solved = true;
        du = du_prev + v;
        plan_ = s.V;
        plan_next_ = 1;
        out.cost_bound = s.lambda1 + s.lambda2;
        if (rateRelaxed(s)) {
          status = ControllerStatus::kRelaxed;
        } else {
          Kac_ = s.law.Ka;
          K2c_ = s.law.K2;
          has_certified_ = true;
        }
      }
    }
  } catch (const std::exception&) {
    solved = false;
  }
  if (!solved) {
    if (!keep_warm) have_warm_ = false;
    // The last solved plan's next move while it lasts (within the bounds: its moves were, from the
    // command it started at, which is the one applied), then the terminal law.
    if (plan_next_ < rp.horizon()) {
      du = du_prev + plan_.segment<2>(2 * plan_next_);
      ++plan_next_;
    } else {
      du = has_certified_ ? Eigen::Vector2d(du_prev + Kac_ * xa + K2c_ * ed) : du_prev;
    }
    status = last_result_.status == scv::sdp::SolverStatus::kTimeBudgetExceeded ? ControllerStatus::kTimeout
                                                                                : ControllerStatus::kFallback;
  }
  return du;
}

std::string LmiController::name() const {
  switch (kind_) {
    case Kind::kFcv:
      return "lmi-fcv";
    case Kind::kOrdinary:
      return "lmi-ordinary";
    case Kind::kSfc:
      return "sfc";
  }
  return "lmi";
}

void LmiController::reset() {
  hist_.clear();
  steps_seen_ = 0;
  last_u_ = ctx_.model.u_trim;
  has_certified_ = has_offline_;
  K1c_ = K1o_;
  K2c_ = K2o_;
  Kac_ = Kao_;
  plan_next_ = std::numeric_limits<int>::max();
  last_sdp_.reset();
  last_sdp_pending_ = false;
  last_solution_.reset();
  have_warm_ = have_initial_warm_;
  warm_ = initial_warm_;
}

const std::optional<scv::sdp::SdpProblem>& LmiController::lastSdp() const {
  if (last_sdp_pending_) {
    last_sdp_pending_ = false;
    try {
      last_sdp_ = problem_->build(hist_.front(), {hist_.begin() + 1, hist_.end()});
      if (tieBroken(kind_, cfg_)) last_sdp_ = problem_->buildTieBreak(*last_sdp_, cfg_.tie_break_weight);
    } catch (const std::exception&) {
      last_sdp_.reset();  // the step's own build failed alike (a failed solve)
    }
  }
  return last_sdp_;
}

bool LmiController::relaxed(const LmiOnlineProblem& p, const VectorXd& x) const {
  if (!p.constrained()) return false;
  const Eigen::Vector2d sl = p.slack(x);
  return boundRelaxed(sl[0], p.bounds().channel[0].terminal()) || boundRelaxed(sl[1], p.bounds().channel[1].terminal());
}

Eigen::Vector2d LmiController::clipToBounds(const Eigen::Vector2d& u) const {
  Eigen::Vector2d v = u;
  for (int c = 0; c < 2; ++c) {
    const auto& l = ctx_.limits.channel[static_cast<std::size_t>(c)];
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    if (bounds_.channel[c].travel) {
      lo = l.travel_min_rad;
      hi = l.travel_max_rad;
    }
    if (bounds_.channel[c].rate) {
      lo = std::max(lo, last_u_[c] - bounds_.channel[c].step);
      hi = std::min(hi, last_u_[c] + bounds_.channel[c].step);
    }
    if (lo <= hi) v[c] = std::clamp(v[c], lo, hi);
  }
  return v;
}

Eigen::Vector2d LmiController::terminalLaw(const Eigen::Vector4d& e0, const Eigen::Vector4d& ed) const {
  return K1c_ * e0 + K2c_ * ed;
}

ControlOutput LmiController::step(const ControlInput& in) {
  const auto t0 = std::chrono::steady_clock::now();
  auto elapsed = [&]() {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  ControlOutput out;
  if (!in.x.allFinite() || !in.x_ref.allFinite()) {
    out.u = last_u_;
    out.status = ControllerStatus::kInvalidInput;
    out.solve_time_ms = elapsed();
    return out;
  }
  const int d = problem_->delay();
  const Eigen::Vector4d e = in.x - in.x_ref;
  hist_.push_front(e);
  // Before d states have been seen the history is padded with the first one (the plant's
  // history is held at its initial state); the step is reported kNotReady.
  while (static_cast<int>(hist_.size()) < d + 1) hist_.push_back(hist_.back());
  while (static_cast<int>(hist_.size()) > d + 1) hist_.pop_back();
  const bool ready = steps_seen_ >= d;
  ++steps_seen_;
  const std::vector<Eigen::Vector4d> past(hist_.begin() + 1, hist_.end());
  const Eigen::Vector4d& ed = hist_[d];

  Eigen::Vector2d du = Eigen::Vector2d::Zero();
  ControllerStatus status = ControllerStatus::kOk;
  // the configured budget, cut to the caller's window (ControlInput::time_left_ms) in real time
  const double budget_ms = cfg_.time_budget_ms > 0.0 && in.time_left_ms > 0.0
                               ? std::min(cfg_.time_budget_ms, in.time_left_ms)
                               : cfg_.time_budget_ms;
  if (rate_problem_) {
    du = stepRate(e, past, budget_ms, elapsed, out, status);
  } else if (kind_ == Kind::kSfc) {
    du = has_offline_ ? Eigen::Vector2d(K1o_ * e + K2o_ * ed) : Eigen::Vector2d::Zero();
    if (!has_offline_)
      status = ControllerStatus::kFallback;
    else if (offline_relaxed_)
      status = ControllerStatus::kRelaxed;
  } else {
    bool solved = false, keep_warm = false;
    try {
      // the paper's problem (exported, compared with CSDP); lmi-ordinary's tie-broken (choice 16)
      const bool tie_break = tieBroken(kind_, cfg_);
      last_sdp_.reset();
      last_sdp_pending_ = true;  // of hist_, which holds e and past until the next step
      // What is solved is the same problem for the normalised history (choice 15): its solution
      // maps back exactly (scaleSolution), and the previous step's checkpoint starts it well.
      // With the eq. 30 split (choice 18) that is the split form: same optimum, M dropped afterwards.
      const LmiOnlineProblem& online = solvedProblem();
      const double sigma = online.normalization(e, past);
      std::vector<Eigen::Vector4d> past_n = past;
      for (auto& p : past_n) p /= sigma;
      const Eigen::Vector2d du_prev = last_u_ - ctx_.model.u_trim;
      const scv::sdp::SdpProblem normalised =
          tie_break ? online.buildTieBreak(online.build(e / sigma, past_n, du_prev, sigma), cfg_.tie_break_weight)
                    : online.build(e / sigma, past_n, du_prev, sigma);
      scv::sdp::SolverOptions& so = solver_.options();
      auto budgetLeft = [&]() { return budget_ms > 0.0 ? std::max(1e-3, budget_ms - elapsed()) : 0.0; };
      so.gap_offset = 1.0 / (sigma * sigma);  // the gap criterion of the paper's scaling (choice 15)
      const bool warm = warm_enabled_ && have_warm_;
      // The warm point is restored to feasibility for the new data along the direction that
      // scales every variable but the moves (recessionDirection, choice 15).
      // With bounds the ray is no recession direction (the bounds' constants are data, and the
      // moves' boxes do not move along it): the warm point starts as it is, infeasible for the new
      // data, which costs fewer iterations than a restoration that inflates the slack (measured:
      // p50 / p99 0.70 / 2.5 ms with it, 0.17 / 1.5 ms without, docs/constrained.md).
      if (warm) warm_.ray = online.constrained() ? Eigen::VectorXd() : online.recessionDirection(warm_.x);
      keep_warm = solveWarm(normalised, warm, budgetLeft);
      // back to the paper's scaling (x and objectives; Z, Y stay those of the normalised problem)
      last_result_.x = online.scaleSolution(last_result_.x, sigma);
      // a point of lastSdp(): the paper's variables come first in the split form
      if (last_result_.x.size() > online.numPaperVariables())
        last_result_.x.conservativeResize(online.numPaperVariables());
      last_result_.primal_objective *= sigma * sigma;
      last_result_.dual_objective *= sigma * sigma;
      out.iterations = last_result_.iterations;
      if (usable(last_result_)) {
        LmiSolution s = problem_->extract(last_result_.x);
        if (s.finite()) {
          du = kind_ == Kind::kFcv ? Eigen::Vector2d(s.U.head<2>()) : Eigen::Vector2d(s.K1 * e + s.K2 * ed);
          if (du.allFinite()) {
            solved = true;
            // A relaxed law is not kept as the fallback: its terminal set breaks the bounds.
            if (relaxed(*problem_, last_result_.x)) {
              status = ControllerStatus::kRelaxed;
            } else {
              K1c_ = s.K1;
              K2c_ = s.K2;
              has_certified_ = true;
            }
            out.cost_bound = s.lambda1 + s.lambda2;
          }
        }
        last_solution_ = std::move(s);
      }
    } catch (const std::exception&) {
      solved = false;  // an exception in the solve is a failed solve: fall back below
    }
    if (!solved) {
      if (!keep_warm) have_warm_ = false;
      du = has_certified_ ? terminalLaw(e, ed) : Eigen::Vector2d::Zero();
      status = last_result_.status == scv::sdp::SolverStatus::kTimeBudgetExceeded ? ControllerStatus::kTimeout
                                                                                  : ControllerStatus::kFallback;
    }
  }
  Eigen::Vector2d u = ctx_.model.u_trim + du;
  if (!u.allFinite()) {  // never publish NaN/Inf
    u = last_u_.allFinite() ? last_u_ : ctx_.model.u_trim;
    status = ControllerStatus::kFallback;
  }
  // Every command inside the actuator bounds, so that the actuator never has to clip: the free
  // moves are there up to the IPM's tolerance; a terminal law (lmi-ordinary, sfc, the fallback)
  // only on its terminal set, and the clip of more than that tolerance is reported.
  if (bounds_.any()) {
    const Eigen::Vector2d clipped = clipToBounds(u);
    if ((clipped - u).cwiseAbs().maxCoeff() > 1e-6 &&
        (status == ControllerStatus::kOk || status == ControllerStatus::kNotReady ||
         status == ControllerStatus::kRelaxed))
      status = ControllerStatus::kClipped;
    u = clipped;
  }
  if (!ready && status == ControllerStatus::kOk) status = ControllerStatus::kNotReady;
  last_u_ = u;
  out.u = u;
  out.status = status;
  out.solve_time_ms = elapsed();
  return out;
}

}  // namespace scv::control
