// nmpc's prediction model: the plant's right-hand side on a generic scalar (exact Jacobians by
// forward-mode automatic differentiation) and the RK4 prediction over the horizon with its
// sensitivities d x / d U (docs/nmpc.md, "Prediction").
#include <Eigen/Dense>
#include <unsupported/Eigen/AutoDiff>

#include <cmath>
#include <stdexcept>

#include "scv/control/nmpc.hpp"

namespace scv::control {

using scv::model::Vec2;
using scv::model::Vec4;

namespace {
using std::exp;
using std::log;
using AD = Eigen::AutoDiffScalar<Eigen::Matrix<double, 10, 1>>;
inline double val(double v) { return v; }
inline double val(const AD& v) { return v.value(); }
}  // namespace

NmpcRhs::NmpcRhs(const scv::model::VehicleParams& p, double contact_smoothing)
    : eps_(contact_smoothing),
      g_(scv::model::planingGeometry(p, scv::model::cavityAtTransom(p))),
      rb_(scv::model::rigidBodyMatrices(p)) {
  if (p.variant != scv::model::ModelVariant::kCorrected || p.plant != scv::model::PlantModel::kNonlinear)
    throw std::invalid_argument(
        "nmpc: the prediction model is the corrected nonlinear plant (model.variant corrected, model.plant nonlinear)");
  M0inv_ = rb_.M0.inverse();
  V_ = p.V;
  L_ = p.L;
  norm_ = M_PI * p.rho * p.m * p.R * p.R * p.L;
}

// The same equations, in the same order, as planingForce() and VehicleDynamics::rhs().
template <class S>
Eigen::Matrix<S, 4, 1> NmpcRhs::operator()(const Eigen::Matrix<S, 4, 1>& x, const Eigen::Matrix<S, 4, 1>& xd,
                                           const Eigen::Matrix<S, 2, 1>& u) const {
  const S gamma3 = x(0) + g_.L * x(2) - xd(0);
  const double clearance = g_.Rc - g_.R;
  const double Rprime = clearance / g_.R;
  const double K = -M_PI * g_.rho * g_.R * g_.R * g_.V * g_.V / (M_PI * g_.rho * g_.m * g_.R * g_.R * g_.L);
  S force_hat = S(0.0);
  const double g3 = val(gamma3);
  if (eps_ > 0.0) {
    // Smoothed switch (docs/nmpc.md, "The planing-force switch"): the immersion of each wall is
    // eps log(1 + exp(x / eps)) of the exact max(x, 0), x the transom's penetration; both walls add.
    auto softplus = [this](const S& v) -> S {
      const double a = val(v);
      const S tail = eps_ * log(1.0 + exp(-(a >= 0.0 ? S(v) : S(-v)) / eps_));
      return a >= 0.0 ? S(v + tail) : tail;
    };
    for (int wall = 0; wall < 2; ++wall) {
      const S pen = wall == 0 ? S(gamma3 - clearance) : S(-clearance - gamma3);
      if (val(pen) < -30.0 * eps_) continue;  // exp(-30): below round-off
      const S h = softplus(pen) / g_.R;
      const S alpha =
          wall == 0 ? S(x(2) - xd(2) + (xd(1) - g_.Rc_dot) / g_.V) : S(x(2) - xd(2) + (xd(1) + g_.Rc_dot) / g_.V);
      const S r = Rprime / (Rprime + h);
      const S gamma1 = (1.0 + h) / (1.0 + 2.0 * h) * (1.0 - r * r);
      force_hat += K * gamma1 * alpha;
    }
  } else if (g3 > clearance || g3 < -clearance) {
    // The exact piecewise-smooth force: the branch is chosen on the value, the derivative is the
    // active piece's.
    S h, alpha;
    if (g3 > clearance) {
      h = (gamma3 - clearance) / g_.R;
      alpha = x(2) - xd(2) + (xd(1) - g_.Rc_dot) / g_.V;
    } else {
      h = (-clearance - gamma3) / g_.R;
      alpha = x(2) - xd(2) + (xd(1) + g_.Rc_dot) / g_.V;
    }
    const S r = Rprime / (Rprime + h);
    const S gamma1 = (1.0 + h) / (1.0 + 2.0 * h) * (1.0 - r * r);
    const S force_N = -M_PI * g_.rho * g_.R * g_.R * g_.V * g_.V * gamma1 * alpha;
    force_hat = force_N / (M_PI * g_.rho * g_.m * g_.R * g_.R * g_.L);
  }
  const S w = x(1), q = x(3);
  S f0 = rb_.A0(0, 0) * w + rb_.A0(0, 1) * q + (rb_.B0(0, 0) * u(0) + rb_.B0(0, 1) * u(1)) + rb_.Fg(0);
  S f1 = rb_.A0(1, 0) * w + rb_.A0(1, 1) * q + (rb_.B0(1, 0) * u(0) + rb_.B0(1, 1) * u(1)) + rb_.Fg(1);
  f0 += force_hat;
  f1 += force_hat * L_;
  Eigen::Matrix<S, 4, 1> dx;
  dx(0) = x(1) - V_ * x(2);
  dx(1) = M0inv_(0, 0) * f0 + M0inv_(0, 1) * f1;
  dx(2) = x(3);
  dx(3) = M0inv_(1, 0) * f0 + M0inv_(1, 1) * f1;
  return dx;
}

template Eigen::Matrix<double, 4, 1> NmpcRhs::operator()(const Eigen::Matrix<double, 4, 1>&,
                                                         const Eigen::Matrix<double, 4, 1>&,
                                                         const Eigen::Matrix<double, 2, 1>&) const;

void NmpcRhs::jacobian(const Vec4& x, const Vec4& xd, const Vec2& u, Vec4& f, Eigen::Matrix<double, 4, 10>& J) const {
  Eigen::Matrix<AD, 4, 1> xa, xda;
  Eigen::Matrix<AD, 2, 1> ua;
  for (int i = 0; i < 4; ++i) {
    xa(i) = AD(x(i), 10, i);
    xda(i) = AD(xd(i), 10, 4 + i);
  }
  for (int i = 0; i < 2; ++i) ua(i) = AD(u(i), 10, 8 + i);
  const Eigen::Matrix<AD, 4, 1> fa = (*this)(xa, xda, ua);
  for (int i = 0; i < 4; ++i) {
    f(i) = fa(i).value();
    // A constant component (dz/dt's and dtheta/dt's rows are linear, but every row carries derivatives).
    if (fa(i).derivatives().size() == 10)
      J.row(i) = fa(i).derivatives().transpose();
    else
      J.row(i).setZero();
  }
}

bool NmpcRhs::contact(const Vec4& x, const Vec4& xd) const {
  const double gamma3 = x(0) + g_.L * x(2) - xd(0), clearance = g_.Rc - g_.R;
  return gamma3 > clearance || gamma3 < -clearance;
}

NmpcPredictor::NmpcPredictor(const scv::model::VehicleParams& p, double T, int d, int horizon, int substeps,
                             double contact_smoothing)
    : rhs_(p, contact_smoothing), h_(T / substeps), d_(d), N_(horizon), S_(substeps) {
  if (d < 1 || horizon < 1 || substeps < 1) throw std::invalid_argument("NmpcPredictor: d, N, S must be >= 1");
  per_.assign(static_cast<std::size_t>(d_ + N_), constantPeriod(Vec4::Zero()));
  const int n = 2 * N_;
  sx_.assign(static_cast<std::size_t>(N_ * (S_ + 1)), Sens::Zero(4, n));
  sf_ = sx_;
  zero_ = sm_ = sst_ = Sens::Zero(4, n);
  for (auto& s : sk_) s = Sens::Zero(4, n);
  ua_.assign(static_cast<std::size_t>(N_), Vec2::Zero());
}

void NmpcPredictor::setActuatorLag(const Vec2& tau) {
  lag_ = false;
  for (int c = 0; c < 2; ++c) {
    if (!(tau[c] >= 0.0) || !std::isfinite(tau[c]))
      throw std::invalid_argument("NmpcPredictor: time_constant_s must be finite and >= 0");
    // The actuator model's update y - expm1(-dt/tau) (target - y): the same a, the same rounding.
    lag_a_[c] = tau[c] > 0.0 ? -std::expm1(-h_ * S_ / tau[c]) : 1.0;
    lag_ = lag_ || tau[c] > 0.0;
  }
  sy_.assign(lag_ ? static_cast<std::size_t>(N_) : 0u, Eigen::Matrix<double, 2, Eigen::Dynamic>::Zero(2, 2 * N_));
}

NmpcPredictor::Period NmpcPredictor::constantPeriod(const Vec4& x) const {
  Period P;
  P.x.assign(static_cast<std::size_t>(S_ + 1), x);
  P.f.assign(static_cast<std::size_t>(S_ + 1), Vec4::Zero());
  return P;
}

NmpcPredictor::Period NmpcPredictor::simulatePeriod(const Vec4& x0, const Vec2& u, const Period& dl) const {
  Period P;
  P.x.resize(static_cast<std::size_t>(S_ + 1));
  P.f.resize(static_cast<std::size_t>(S_ + 1));
  P.x[0] = x0;
  const double h = h_;
  for (int s = 0; s < S_; ++s) {
    const auto i = static_cast<std::size_t>(s);
    const Vec4& x = P.x[i];
    const Vec4 xdm = 0.5 * (dl.x[i] + dl.x[i + 1]) + (h / 8.0) * (dl.f[i] - dl.f[i + 1]);
    const Vec4 k1 = rhs_(x, dl.x[i], u);
    const Vec4 k2 = rhs_(Vec4(x + 0.5 * h * k1), xdm, u);
    const Vec4 k3 = rhs_(Vec4(x + 0.5 * h * k2), xdm, u);
    const Vec4 k4 = rhs_(Vec4(x + h * k3), dl.x[i + 1], u);
    P.f[i] = k1;
    P.x[i + 1] = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  const auto e = static_cast<std::size_t>(S_);
  P.f[e] = rhs_(P.x[e], dl.x[e], u);  // the left derivative at the period's end (same input)
  return P;
}

void NmpcPredictor::predict(const Vec4& x0, const std::vector<Period>& past, const Eigen::VectorXd& du,
                            const Vec2& u_trim, bool sens, const Vec2& y_prev) {
  if (static_cast<int>(past.size()) != d_ || du.size() != 2 * N_)
    throw std::invalid_argument("NmpcPredictor::predict: wrong sizes");
  // The applied inputs: the commands, or with a lag y(j) = y(j-1) + a (u(j) - y(j-1)) (the actuator
  // model's step; its travel and rate clamps are inactive for bounded commands, docs/nmpc.md) and
  // d y(j) / d U = (1 - a) d y(j-1) / d U + a d u(j) / d U.
  for (int j = 0; j < N_; ++j) {
    const Vec2 uc = u_trim + du.segment<2>(2 * j);
    if (!lag_) {
      ua_[static_cast<std::size_t>(j)] = uc;
      continue;
    }
    const Vec2 y0 = j == 0 ? y_prev : ua_[static_cast<std::size_t>(j - 1)];
    Vec2 y;
    for (int c = 0; c < 2; ++c) y[c] = y0[c] + lag_a_[c] * (uc[c] - y0[c]);
    ua_[static_cast<std::size_t>(j)] = y;
    if (sens) {
      auto& Sy = sy_[static_cast<std::size_t>(j)];
      if (j == 0)
        Sy.setZero();
      else
        Sy.leftCols(2 * j) =
            (Vec2::Ones() - lag_a_).asDiagonal() * sy_[static_cast<std::size_t>(j - 1)].leftCols(2 * j);
      Sy.middleCols(2 * j, 2) = lag_a_.asDiagonal();
    }
  }
  for (int p = 0; p < d_; ++p) per_[static_cast<std::size_t>(p)] = past[static_cast<std::size_t>(p)];
  const double h = h_;
  const std::size_t S1 = static_cast<std::size_t>(S_ + 1);
  Vec4 f;
  Eigen::Matrix<double, 4, 10> J;
  for (int j = 0; j < N_; ++j) {
    if (!sens) {
      per_[static_cast<std::size_t>(d_ + j)] =
          simulatePeriod(j == 0 ? x0 : per_[static_cast<std::size_t>(d_ + j - 1)].x[S1 - 1],
                         ua_[static_cast<std::size_t>(j)], per_[static_cast<std::size_t>(j)]);
      continue;
    }
    Period& P = per_[static_cast<std::size_t>(d_ + j)];
    const Period& dl = per_[static_cast<std::size_t>(j)];
    const bool dsens = j >= d_;  // the delayed period is predicted (depends on U)
    const std::size_t base = static_cast<std::size_t>(j) * S1, dbase = dsens ? (base - d_ * S1) : 0;
    const Eigen::Index nc = 2 * (j + 1), cu = 2 * j;  // columns of U this period depends on; u(j)'s
    const Vec2 u = ua_[static_cast<std::size_t>(j)];
    P.x[0] = j == 0 ? x0 : per_[static_cast<std::size_t>(d_ + j - 1)].x[S1 - 1];
    if (j == 0)
      sx_[base].setZero();
    else
      sx_[base].leftCols(nc) = sx_[base - 1].leftCols(nc);
    // k = f(xs, xd, u), Sk = Jx Ss + Jd Sd + Ju E_u(j)
    auto stage = [&](const Vec4& xs, const Sens* Ss, const Vec4& xd, const Sens* Sd, Vec4& k, Sens& Sk) {
      rhs_.jacobian(xs, xd, u, k, J);
      if (Ss)
        Sk.leftCols(nc).noalias() = J.leftCols<4>() * Ss->leftCols(nc);
      else
        Sk.leftCols(nc).setZero();
      if (Sd) Sk.leftCols(nc).noalias() += J.middleCols<4>(4) * Sd->leftCols(nc);
      if (lag_)
        Sk.leftCols(nc).noalias() += J.rightCols<2>() * sy_[static_cast<std::size_t>(j)].leftCols(nc);
      else
        Sk.middleCols(cu, 2) += J.rightCols<2>();
    };
    for (int s = 0; s < S_; ++s) {
      const auto i = static_cast<std::size_t>(s);
      const Vec4 x = P.x[i];
      const Vec4 xdm = 0.5 * (dl.x[i] + dl.x[i + 1]) + (h / 8.0) * (dl.f[i] - dl.f[i + 1]);
      const Sens* Sd0 = dsens ? &sx_[dbase + i] : nullptr;
      const Sens* Sd1 = dsens ? &sx_[dbase + i + 1] : nullptr;
      if (dsens)
        sm_.leftCols(nc) = 0.5 * (sx_[dbase + i].leftCols(nc) + sx_[dbase + i + 1].leftCols(nc)) +
                           (h / 8.0) * (sf_[dbase + i].leftCols(nc) - sf_[dbase + i + 1].leftCols(nc));
      const Sens& Sx = sx_[base + i];
      Vec4 k1, k2, k3, k4;
      stage(x, &Sx, dl.x[i], Sd0, k1, sk_[0]);
      sst_.leftCols(nc) = Sx.leftCols(nc) + (0.5 * h) * sk_[0].leftCols(nc);
      stage(Vec4(x + 0.5 * h * k1), &sst_, xdm, dsens ? &sm_ : nullptr, k2, sk_[1]);
      sst_.leftCols(nc) = Sx.leftCols(nc) + (0.5 * h) * sk_[1].leftCols(nc);
      stage(Vec4(x + 0.5 * h * k2), &sst_, xdm, dsens ? &sm_ : nullptr, k3, sk_[2]);
      sst_.leftCols(nc) = Sx.leftCols(nc) + h * sk_[2].leftCols(nc);
      stage(Vec4(x + h * k3), &sst_, dl.x[i + 1], Sd1, k4, sk_[3]);
      P.f[i] = k1;
      sf_[base + i].leftCols(nc) = sk_[0].leftCols(nc);
      P.x[i + 1] = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
      sx_[base + i + 1].leftCols(nc) = Sx.leftCols(nc) + (h / 6.0) * (sk_[0].leftCols(nc) + 2.0 * sk_[1].leftCols(nc) +
                                                                      2.0 * sk_[2].leftCols(nc) + sk_[3].leftCols(nc));
    }
    const std::size_t e = S1 - 1;
    stage(P.x[e], &sx_[base + e], dl.x[e], dsens ? &sx_[dbase + e] : nullptr, f, sf_[base + e]);
    P.f[e] = f;
  }
}

const Vec4& NmpcPredictor::state(int j) const {
  if (j < N_) return per_[static_cast<std::size_t>(d_ + j)].x[0];
  return per_[static_cast<std::size_t>(d_ + N_ - 1)].x[static_cast<std::size_t>(S_)];
}

const Eigen::Matrix<double, 4, Eigen::Dynamic>& NmpcPredictor::sensitivity(int j) const {
  const std::size_t S1 = static_cast<std::size_t>(S_ + 1);
  if (j < N_) return sx_[static_cast<std::size_t>(j) * S1];
  return sx_[static_cast<std::size_t>(N_ - 1) * S1 + S1 - 1];
}

bool NmpcPredictor::anyContact() const {
  for (int j = 0; j < N_; ++j)
    for (int s = 0; s <= S_; ++s)
      if (rhs_.contact(per_[static_cast<std::size_t>(d_ + j)].x[static_cast<std::size_t>(s)],
                       per_[static_cast<std::size_t>(j)].x[static_cast<std::size_t>(s)]))
        return true;
  return false;
}

}  // namespace scv::control
