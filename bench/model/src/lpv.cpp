#include "scv/model/lpv.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unsupported/Eigen/MatrixFunctions>

#include "scv/model/cavity.hpp"
#include "scv/model/dynamics.hpp"
#include "scv/model/planing.hpp"

namespace scv::model {

std::vector<PolytopeVertex> polytopeVertices(const VehicleParams& p) {
  return {{p.pi1_min, p.pi3_min}, {p.pi1_max, p.pi3_min}, {p.pi1_min, p.pi3_max}, {p.pi1_max, p.pi3_max}};
}

namespace {
LpvModel correctedLpv(const VehicleParams& p) {
  LpvModel m;
  const RigidBodyMatrices rb = rigidBodyMatrices(p);
  const Eigen::Matrix2d Minv = rb.M0.inverse();
  const Eigen::Matrix2d A = Minv * rb.A0;
  const Eigen::Matrix2d B = Minv * rb.B0;
  const Eigen::Vector2d G = Minv * rb.Fg;  // = [g; 0]: Fg is M0's first column times g
  m.kp = Minv * Eigen::Vector2d(1.0, p.L);
  m.A0.setZero();
  m.A0(0, 1) = 1.0;
  m.A0(0, 2) = -p.V;
  m.A0(2, 3) = 1.0;
  m.A0(1, 1) = A(0, 0);
  m.A0(1, 3) = A(0, 1);
  m.A0(3, 1) = A(1, 0);
  m.A0(3, 3) = A(1, 1);
  m.B.row(1) = B.row(0);
  m.B.row(3) = B.row(1);
  m.G << 0.0, G(0), 0.0, G(1);
  // F_hat = -pi1 (theta - theta_tau + w_tau/V) - pi3 (z + L theta - z_tau), entering through kp.
  Eigen::RowVector4d c_pi1_now(0, 0, -1, 0), c_pi3_now(-1, 0, -p.L, 0);
  Eigen::RowVector4d c_pi1_del(0, -1.0 / p.V, 1, 0), c_pi3_del(1, 0, 0, 0);
  for (int r = 0; r < 2; ++r) {
    const int row = r == 0 ? 1 : 3;
    m.A_pi1.row(row) = m.kp(r) * c_pi1_now;
    m.A_pi3.row(row) = m.kp(r) * c_pi3_now;
    m.Ad_pi1.row(row) = m.kp(r) * c_pi1_del;
    m.Ad_pi3.row(row) = m.kp(r) * c_pi3_del;
  }
  m.delay_factored = true;
  return m;
}

// The paper's eq. 10 exactly as printed (numbers for V = 75 m/s, L = 1.8 m), including its typos.
LpvModel printedLpv(const VehicleParams& p) {
  LpvModel m;
  m.A0 << 0, 1, -75, 0,    //
      0, 15.30, 0, 79.94,  //
      0, 0, 0, 1,          //
      0, -13.27, 0, 0;     // printed A(4,4) = 0
  // A(2,1) = 4.41 pi1, A(2,3) = 4.41 (pi1 + 1.8 pi3), A(4,1) = -5.52 pi1, A(4,3) = -5.52 (pi1 + 1.8 pi3)
  m.A_pi1(1, 0) = 4.41;
  m.A_pi1(1, 2) = 4.41;
  m.A_pi1(3, 0) = -5.52;
  m.A_pi1(3, 2) = -5.52;
  m.A_pi3(1, 2) = 4.41 * 1.8;
  m.A_pi3(3, 2) = -5.52 * 1.8;
  // Ad row 2: [-4.41 pi3, -4.41 pi1, 0.0589 pi1, 0]; row 4: [5.52 pi3, 5.52 pi1, -0.0696 pi1, 0]
  m.Ad_pi3(1, 0) = -4.41;
  m.Ad_pi1(1, 1) = -4.41;
  m.Ad_pi1(1, 2) = 0.0589;
  m.Ad_pi3(3, 0) = 5.52;
  m.Ad_pi1(3, 1) = 5.52;
  m.Ad_pi1(3, 2) = -0.0696;
  m.B << 0, 0, 205.95, 941.84, 0, 0, -243.31, 752.08;
  m.G << 0, 9.81, 0, 0;
  m.kp << -4.41, 5.52;  // the printed planing gains
  m.delay_factored = false;
  (void)p;
  return m;
}
}  // namespace

LpvModel buildLpvModel(const VehicleParams& p) {
  LpvModel m = p.variant == ModelVariant::kCorrected ? correctedLpv(p) : printedLpv(p);
  m.variant = p.variant;
  m.V = p.V;
  m.tau = p.tau();
  m.Cd << 1, 0, 0, 0, 0, -1.0 / p.V, 1, 0;
  m.vertices = polytopeVertices(p);
  return m;
}

Vec2 trimInput(const LpvModel& lpv) {
  Eigen::Matrix2d Bwq;
  Bwq << lpv.B(1, 0), lpv.B(1, 1), lpv.B(3, 0), lpv.B(3, 1);
  const Eigen::Vector2d Gwq(lpv.G(1), lpv.G(3));
  Eigen::FullPivLU<Eigen::Matrix2d> lu(Bwq);
  if (!lu.isInvertible()) throw std::runtime_error("trimInput: B_wq is singular, no trim input");
  return -lu.solve(Gwq);
}

SampledPair sampleZoh(const Mat4& A, const Mat4& Ad, const Mat42& B, const Vec4& G, double T) {
  // exp([A I; 0 0] T) = [e^{AT}, int_0^T e^{As} ds; 0, I]
  Eigen::Matrix<double, 8, 8> M = Eigen::Matrix<double, 8, 8>::Zero();
  M.topLeftCorner<4, 4>() = A * T;
  M.topRightCorner<4, 4>() = Mat4::Identity() * T;
  const Eigen::Matrix<double, 8, 8> E = M.exp();
  const Mat4 Phi = E.topLeftCorner<4, 4>();
  const Mat4 Gamma = E.topRightCorner<4, 4>();
  return SampledPair{Phi, Gamma * Ad, Gamma * B, Gamma * G};
}

DiscreteDelayModel discretize(const LpvModel& lpv, double T, const std::string& method, bool allow_rounding) {
  if (!(T > 0) || !std::isfinite(T)) throw std::invalid_argument("discretize: sample time must be > 0");
  if (method != "zoh" && method != "euler")
    throw std::invalid_argument("discretize: unknown method '" + method + "' (expected zoh or euler)");
  const double ratio = lpv.tau / T;
  const double d = std::round(ratio);
  if (std::abs(ratio - d) > 1e-9 && !allow_rounding) {
    std::ostringstream os;
    os.precision(12);
    os << "discretize: tau/T = " << lpv.tau << "/" << T << " = " << ratio
       << " is not an integer within 1e-9 (choose T = tau/d, or allow rounding explicitly)";
    throw std::invalid_argument(os.str());
  }
  if (d < 1) throw std::invalid_argument("discretize: tau/T rounds to 0 (sample time longer than the delay)");
  DiscreteDelayModel out;
  out.T = T;
  out.d = static_cast<int>(d);
  out.method = method;
  out.vertices = lpv.vertices;
  out.Cd = lpv.Cd;
  out.variant = toString(lpv.variant);
  out.tau = lpv.tau;
  out.delay_factored = lpv.delay_factored;
  for (const auto& v : lpv.vertices) {
    const Mat4 A = lpv.A(v.pi1, v.pi3), Ad = lpv.Ad(v.pi1, v.pi3);
    if (method == "zoh") {
      const SampledPair s = sampleZoh(A, Ad, lpv.B, lpv.G, T);
      out.A.push_back(s.A);
      out.Ad.push_back(s.Ad);
      out.B_vertex.push_back(s.B);
      out.G_vertex.push_back(s.G);
    } else {
      out.A.push_back(Mat4::Identity() + T * A);
      out.Ad.push_back(T * Ad);
      out.B_vertex.push_back(T * lpv.B);
      out.G_vertex.push_back(T * lpv.G);
    }
  }
  if (method == "zoh") {
    // The seam has one B and G: use the inside-the-cavity (pi = 0) sampling, where the vehicle
    // normally is and where the trim is defined.
    const SampledPair s0 = sampleZoh(lpv.A0, Mat4::Zero(), lpv.B, lpv.G, T);
    out.B = s0.B;
    out.G = s0.G;
  } else {
    out.B = T * lpv.B;
    out.G = T * lpv.G;
  }
  out.u_trim = trimInput(lpv);
  return out;
}

namespace {
// Maximises f on [a, b] after a coarse grid scan (f is smooth and unimodal near its maximum).
template <class F>
std::pair<double, double> maximise(F&& f, double a, double b) {
  const int N = 2000;
  int best = 0;
  double fbest = -INFINITY;
  for (int i = 0; i <= N; ++i) {
    const double v = f(a + (b - a) * i / N);
    if (v > fbest) fbest = v, best = i;
  }
  double lo = a + (b - a) * std::max(0, best - 1) / N, hi = a + (b - a) * std::min(N, best + 1) / N;
  const double gr = (std::sqrt(5.0) - 1) / 2;
  double x1 = hi - gr * (hi - lo), x2 = lo + gr * (hi - lo);
  double f1 = f(x1), f2 = f(x2);
  for (int it = 0; it < 100; ++it) {
    if (f1 > f2) {
      hi = x2, x2 = x1, f2 = f1, x1 = hi - gr * (hi - lo), f1 = f(x1);
    } else {
      lo = x1, x1 = x2, f1 = f2, x2 = lo + gr * (hi - lo), f2 = f(x2);
    }
  }
  const double x = 0.5 * (lo + hi);
  return {x, f(x)};
}
}  // namespace

PiSupremum piSupremum(const VehicleParams& p) {
  const Cavity c = cavityAtTransom(p);
  const double Rp = (c.Rc - p.R) / p.R;
  const double k = p.V * p.V / (p.m * p.L);
  PiSupremum s;
  auto pi1 = [&](double h) { return k * planingGamma1(h, Rp); };
  auto pi3 = [&](double h) { return pi1(h) * (-c.Rc_dot / p.V) / (p.R * h + c.Rc - p.R); };
  std::tie(s.h_at_pi1, s.pi1) = maximise(pi1, 0.0, 50.0);
  std::tie(s.h_at_pi3, s.pi3) = maximise(pi3, 0.0, 50.0);
  return s;
}

}  // namespace scv::model
