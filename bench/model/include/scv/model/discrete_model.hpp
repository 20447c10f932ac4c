#pragma once
// The discrete LPV time-delay model that controllers are designed from:
//   x(k+1) = A_i x(k) + Ad_i x(k-d) + B u(k) + G,   [A Ad] in Co{[A_i Ad_i], i = 1..n_vertices}
// State x = [z, w, theta, q] (m, m/s, rad, rad/s), input u = [delta_f, delta_c] (rad, absolute).
// This header is the seam between the model library (which fills it) and the controllers
// (which only read it); it carries no behaviour on purpose.
#include <Eigen/Dense>
#include <string>
#include <vector>

namespace scv::model {

using Vec2 = Eigen::Vector2d;
using Vec4 = Eigen::Vector4d;
using Mat4 = Eigen::Matrix4d;
using Mat42 = Eigen::Matrix<double, 4, 2>;
using Mat24 = Eigen::Matrix<double, 2, 4>;

struct PolytopeVertex {
  double pi1 = 0.0;
  double pi3 = 0.0;
};

struct DiscreteDelayModel {
  double T = 0.008;                      // sample time, s
  int d = 3;                             // delay in samples, tau / T
  std::string method = "zoh";            // "zoh" or "euler"
  std::vector<PolytopeVertex> vertices;  // (pi1, pi3) of each vertex
  std::vector<Mat4> A;                   // one per vertex
  std::vector<Mat4> Ad;                  // one per vertex (rank 1: kp [pi3 pi1] Cd, mapped by ZOH)
  Mat42 B = Mat42::Zero();
  Vec4 G = Vec4::Zero();       // gravity, per sample
  Vec2 u_trim = Vec2::Zero();  // holds constant depth inside the cavity
  // Ad_i = Ad_i * Cd^+ * Cd: the delay acts only through Cd x(k-d) =
  // [z(k-d), theta(k-d) - w(k-d)/V]. Controllers use it to reduce the delay variables.
  Mat24 Cd = Mat24::Zero();
  // Added by the model library (append-only):
  double tau = 0.024;                 // continuous delay L/V, s (d*T up to rounding)
  std::string variant = "corrected";  // "corrected" or "as-printed" (model.variant)
  // true when Ad_i = Ad_i Cd^+ Cd holds exactly (corrected variant); the printed Ad of the
  // "as-printed" variant also acts on w(k-d) and theta(k-d) in another ratio, so it does not.
  bool delay_factored = true;
  // ZOH maps B and G through Gamma_i = int_0^T e^{A_i s} ds, which depends on the vertex: B and G
  // above are the pi = 0 (inside the cavity) ones; these are per vertex (Euler: all equal to B, G).
  std::vector<Mat42> B_vertex;
  std::vector<Vec4> G_vertex;
};

}  // namespace scv::model
