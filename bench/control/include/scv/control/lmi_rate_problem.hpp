#pragma once
// The constrained LMI predictive problem in rate form (docs/constrained.md): the paper's problem
// (lmi_controller.hpp) written for the augmented state xa(k) = [e(k); du(k-1)] with the move
// v(k) = du(k) - du(k-1) as its input,
//   xa(k+1) = Aa_i xa(k) + Ada_i xa(k-d) + Ba v(k),
//   Aa_i = [A_i, B; 0, I],  Ada_i = [Ad_i, 0; 0, 0] = [Adr_i; 0] Cda,  Ba = [B; I],  Cda = [Cd, 0],
// so that a rate bound is a bound on the input and a travel bound a bound on the state, both
// certified on the terminal set {xa' Q^-1 xa + sum_j xi_j' Kd~^-1 xi_j <= 1} by Kothare-style
// LMIs (Kothare, Balakrishnan & Morari 1996), which the Lyapunov-Krasovskii decrease keeps
// invariant under the terminal law v = K1 xa + K2~ Cd e(k-d):
//   rate    |c' v| <= r:      [r^2 + s, c'[Y1 Y2]; *, blkdiag(Q, Kd~)] >= 0
//   travel  |c' du| <= b:     b^2 + s - Q(4 + c, 4 + c) >= 0
// with slacks s >= 0 (one for the rate bounds, one for the travel bounds, each weighted
// slack_weight / its smallest squared bound) that relax them where no point keeps them (the
// state is outside the region the LMIs certify). The N free moves carry hard bounds:
//   |v_j| <= r  and  lo <= du(k-1) + v_0 + ... + v_j <= hi.
// Stage cost |e|^2_Qbar + |du|^2_Rbar (on xa: blkdiag(Qbar, Rbar)) + |v|^2_Rv.
// Common Lyapunov matrices (E1 = Q, E2 = Kd~), eq. 30 as printed (four blocks per vertex).
//
// The scaled terminal set (mpc.lmi.terminal: scaled; docs/constrained.md): eq. 30 is linear and
// homogeneous in (Q, Kd~, Y1, Y2, lambda2), so a shape (Q0, Kd0, Y10, Y20) that satisfies it with
// lambda2 = 1 (the offline design divided by its lambda2) satisfies it with everything times
// alpha > 0, with the same terminal law. With (Q, Kd~, Y1, Y2) = lambda2 (Q0, Kd0, Y10, Y20) the
// decrease blocks are dropped (certified once, offline), lambda2 is the set's scale, and the
// terminal bounds become linear in it:
//   rate    r^2 + s - lambda2 c'[Y10 Y20] blkdiag(Q0, Kd0)^-1 [Y10 Y20]'c >= 0  (1 x 1)
//   travel  b^2 + s - lambda2 Q0(4 + c, 4 + c) >= 0                           (1 x 1)
// A restriction of the online problem: its points are the online problem's points.
#include <Eigen/Dense>
#include <utility>
#include <vector>

#include "scv/control/lmi_controller.hpp"
#include "scv/sdp/lmi_problem.hpp"
#include "scv/sdp/sdp_problem.hpp"

namespace scv::control {

using Vec6 = Eigen::Matrix<double, 6, 1>;
using Mat26 = Eigen::Matrix<double, 2, 6>;

// The terminal law of the rate form: v = Ka [e; du(k-1)] + K2 e(k-d), du(k) = du(k-1) + v.
struct RateLaw {
  Mat26 Ka = Mat26::Zero();
  Eigen::Matrix<double, 2, 4> K2 = Eigen::Matrix<double, 2, 4>::Zero();  // K2~ Cd
  Eigen::Vector2d move(const Eigen::Vector4d& e, const Eigen::Vector2d& du_prev, const Eigen::Vector4d& ed) const {
    Vec6 xa;
    xa << e, du_prev;
    return Ka * xa + K2 * ed;
  }
};

struct RateSolution {
  Eigen::VectorXd V;  // 2N stacked moves v(k+j)
  double lambda1 = 0.0, lambda2 = 0.0;
  double slack = 0.0, slack_travel = 0.0;  // of the terminal rate bounds, of the terminal travel bounds
  Eigen::MatrixXd Q;                       // 6 x 6
  Eigen::MatrixXd Kd;                      // r x r
  Eigen::MatrixXd Y1, Y2;                  // 2 x 6, 2 x r (Ka = Y1 Q^-1, K2 = Y2 Kd^-1 Cd)
  RateLaw law;
  bool finite() const;
};

// The fixed shape of the scaled terminal set: (Q, Kd~, Y1, Y2) = lambda2 (Q, Kd, Y1, Y2) of this.
struct RateTerminalShape {
  Eigen::MatrixXd Q, Kd, Y1, Y2;  // 6 x 6, r x r, 2 x 6, 2 x r
  // A solution divided by its lambda2 (> 0).
  static RateTerminalShape of(const RateSolution& s);
};

class LmiRateProblem {
 public:
  // bounds: on du = u - u_trim; `rate_weight` the Rv diagonal on the moves v. With `shape` the
  // scaled-terminal-set problem (the decrease LMIs dropped; certify the shape with
  // decreaseEigenvalues first), without it the online problem. decrease_margin m in [0, 1): eq. 30
  // tightened to F_i >= m D_i (D_i its diagonal blocks: Q, Kd~, Q, lambda2 I, lambda2 I, Kd~; still
  // linear and homogeneous), so that its solution satisfies eq. 30 strictly (the scaled set's
  // offline design; the optimum of the untightened one is on its boundary).
  LmiRateProblem(const scv::model::DiscreteDelayModel& model, const LmiControllerConfig& cfg, double V,
                 const LmiInputBounds& bounds, const Eigen::Vector2d& rate_weight,
                 const RateTerminalShape* shape = nullptr, double decrease_margin = 0.0);

  bool scaled() const { return scaled_; }
  // The eq. 30 block matrices (the LMI as the online problem states it, F_i >= 0) at (Q, Kd~, Y1,
  // Y2, lambda2) of `s`, by direct computation: per vertex lambda_min(F_i) and ||F_i||_2.
  std::vector<std::pair<double, double>> decreaseEigenvalues(const RateSolution& s) const;

  int horizon() const { return N_; }
  int delay() const { return d_; }
  int numVertices() const { return static_cast<int>(Aa_.size()); }
  int numDecisionVariables() const { return m_dec_; }
  const LmiInputBounds& bounds() const { return bounds_; }

  // The history divided by `scale` (normalization()), the bounds' constants with it.
  scv::sdp::SdpProblem build(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                             const Eigen::Vector2d& du_prev, double scale = 1.0) const;
  double normalization(const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                       const Eigen::Vector2d& du_prev) const;
  // U -> s U, all others -> s^2 (the problem is homogeneous in the data, bounds included).
  Eigen::VectorXd scaleSolution(const Eigen::VectorXd& x, double s) const;
  RateSolution extract(const Eigen::VectorXd& x) const;
  // The inverse of extract: s as this problem's decision vector (online: V, lambda1, lambda2, Q,
  // Kd~, Y1, Y2, slacks; scaled: V, lambda1, lambda2, slacks), e.g. a scaled solution as a point
  // of the online problem.
  Eigen::VectorXd embed(const RateSolution& s) const;

  // Independent a posteriori checks from the recovered solution, by direct matrix computation.
  struct Certificate {
    double move_margin = 0.0;       // min distance of the moves to their rate and travel bounds
    double rate_margin = 0.0;       // min over channels of r - max |c' v| on the terminal set
    double travel_margin = 0.0;     // min over channels of b - max |c' du| on the terminal set
    double terminal_margin = 0.0;   // min over vertices of 1 - (the predicted terminal point's level)
    double decrease_max_eig = 0.0;  // max over vertices of lambda_max(Delta V + stage cost form) / lambda2
    double decrease_scale = 0.0;
  };
  Certificate certify(const RateSolution& s, const Eigen::Vector4d& e0, const std::vector<Eigen::Vector4d>& past,
                      const Eigen::Vector2d& du_prev) const;
  // Predicted augmented states xa(k+1..k+N) at one vertex.
  std::vector<Vec6> predict(int vertex, const Eigen::VectorXd& V, const Eigen::Vector4d& e0,
                            const std::vector<Eigen::Vector4d>& past, const Eigen::Vector2d& du_prev) const;

 private:
  int N_, d_, r_;
  LmiInputBounds bounds_;
  Eigen::Matrix<double, 6, 6> Qa_;
  Eigen::Matrix2d Rv_;
  std::vector<Eigen::Matrix<double, 6, 6>> Aa_;
  std::vector<Eigen::MatrixXd> Adra_;  // 6 x r: Ada_i = Adra_i Cda
  Eigen::Matrix<double, 6, 2> Ba_;
  Eigen::MatrixXd Cda_;  // r x 6
  int m_dec_ = 0, m_par_ = 0;
  bool scaled_ = false;
  RateTerminalShape shape_;  // scaled: the fixed shape; its law is the terminal law
  RateLaw shape_law_;
  int u_first_ = -1, lambda1_ = -1, lambda2_ = -1, slack_ = -1, slack_travel_ = -1;
  scv::sdp::SymMatrixVar Qv_, Kdv_;
  scv::sdp::MatrixVar Y1_, Y2_;
  int p_travel_h_[2] = {-1, -1}, p_travel_m_[2] = {-1, -1}, p_rate_[2] = {-1, -1}, p_prev_[2] = {-1, -1};
  int p_term_rate_[2] = {-1, -1}, p_term_travel_[2] = {-1, -1};
  scv::sdp::ParametricSdp sdp_;  // the structure; build() sets the data
};

}  // namespace scv::control
