// nmpc: the nonlinear MPC's configuration, its Ipopt NLP and the controller (docs/nmpc.md).
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <coin/IpIpoptApplication.hpp>
#include <coin/IpSolveStatistics.hpp>
#include <coin/IpTNLP.hpp>
#include <limits>
#include <stdexcept>

#include "scv/common/config.hpp"
#include "scv/control/baseline.hpp"
#include "scv/control/nmpc.hpp"

namespace scv::control {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using scv::model::Vec2;
using scv::model::Vec4;

namespace {
constexpr double kIpoptInf = 2e19;  // Ipopt's "no bound" (nlp_lower/upper_bound_inf 1e19)
}

// The NLP: n = 2N variables du, m = the rate rows du(j) - du(j-1) (j >= 1; the first move's rate
// bound is folded into du(0)'s box). The cost and its derivatives come from NmpcPredictor.
class NmpcNlp : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;
  explicit NmpcNlp(NmpcController& c) : c_(c) {}

  // Set per solve.
  std::chrono::steady_clock::time_point deadline;
  bool has_deadline = false, timed_out = false;
  const VectorXd* init_x = nullptr;
  const VectorXd *init_zl = nullptr, *init_zu = nullptr, *init_lambda = nullptr;

  // The cost at du and, with grad/hess, its gradient and Gauss-Newton Hessian.
  double evaluate(const VectorXd& du, VectorXd* grad, MatrixXd* hess) {
    const bool need_sens = grad != nullptr || hess != nullptr;
    if (!(cached_ && du.size() == cache_du_.size() && du == cache_du_ && (cache_sens_ || !need_sens))) {
      c_.pred_.predict(c_.x_, c_.past_, du, c_.u_trim_, need_sens, c_.last_y_);
      cache_du_ = du;
      cache_sens_ = need_sens;
      cached_ = true;
    }
    const NmpcPredictor& p = c_.pred_;
    const int N = p.horizon(), d = p.delay(), n = 2 * N;
    const Eigen::Vector4d& qw = c_.cfg_.q_weights;
    const Eigen::Vector2d& rw = c_.cfg_.r_weights;
    const double rho = c_.cfg_.rate_weight;
    double J = 0.0;
    if (grad) grad->setZero(n);
    if (hess) hess->setZero(n, n);
    for (int j = 1; j < N; ++j) {
      const Vec4 e = p.state(j) - c_.xref_;
      J += e.dot(qw.cwiseProduct(e));
      if (grad) grad->noalias() += 2.0 * p.sensitivity(j).transpose() * qw.cwiseProduct(e);
      if (hess) hess->noalias() += 2.0 * p.sensitivity(j).transpose() * qw.asDiagonal() * p.sensitivity(j);
    }
    // Terminal: E = [e(N); e(N-1); ...; e(N-d)] weighted by P.
    const int na = 4 * (d + 1);
    VectorXd E(na);
    for (int i = 0; i <= d; ++i) E.segment<4>(4 * i) = p.state(N - i) - c_.xref_;
    const VectorXd PE = c_.P_ * E;
    J += E.dot(PE);
    if (grad || hess) {
      sE_.resize(na, n);
      for (int i = 0; i <= d; ++i) sE_.middleRows(4 * i, 4) = p.sensitivity(N - i);
      if (grad) grad->noalias() += 2.0 * sE_.transpose() * PE;
      if (hess) hess->noalias() += 2.0 * sE_.transpose() * (c_.P_ * sE_);
    }
    // Inputs: R on du, rho on the moves (du(-1) = the last command's deviation).
    const Vec2 dprev = c_.last_u_ - c_.u_trim_;
    for (int j = 0; j < N; ++j) {
      const Vec2 u = du.segment<2>(2 * j);
      const Vec2 mv = u - (j == 0 ? dprev : Vec2(du.segment<2>(2 * j - 2)));
      J += u.dot(rw.cwiseProduct(u)) + rho * mv.squaredNorm();
      if (grad) {
        grad->segment<2>(2 * j) += 2.0 * rw.cwiseProduct(u) + 2.0 * rho * mv;
        if (j > 0) grad->segment<2>(2 * j - 2) -= 2.0 * rho * mv;
      }
      if (hess) {
        for (int c = 0; c < 2; ++c) {
          (*hess)(2 * j + c, 2 * j + c) += 2.0 * rw[c] + 2.0 * rho;
          if (j > 0) {
            (*hess)(2 * j - 2 + c, 2 * j - 2 + c) += 2.0 * rho;
            (*hess)(2 * j + c, 2 * j - 2 + c) -= 2.0 * rho;
            (*hess)(2 * j - 2 + c, 2 * j + c) -= 2.0 * rho;
          }
        }
      }
    }
    return J;
  }
  void invalidate() { cached_ = false; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h, IndexStyleEnum& style) override {
    n = 2 * c_.cfg_.horizon;
    m = static_cast<Index>(c_.rate_rows_.size());
    nnz_jac = 2 * m;
    nnz_h = n * (n + 1) / 2;
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    for (Index i = 0; i < n; ++i) {
      xl[i] = std::isfinite(c_.lb_[i]) ? c_.lb_[i] : -kIpoptInf;
      xu[i] = std::isfinite(c_.ub_[i]) ? c_.ub_[i] : kIpoptInf;
    }
    for (Index k = 0; k < m; ++k) {
      const int ch = c_.rate_rows_[static_cast<std::size_t>(k)][0];
      const double step = c_.ctx_.limits.channel[static_cast<std::size_t>(ch)].rate_max_rad_s * c_.T_;
      gl[k] = -step;
      gu[k] = step;
    }
    return true;
  }
  bool get_starting_point(Index n, bool init_x_req, Number* x, bool init_z, Number* z_L, Number* z_U, Index m,
                          bool init_lambda, Number* lambda) override {
    if (init_x_req) {
      for (Index i = 0; i < n; ++i) {
        double v = init_x ? (*init_x)[i] : 0.0;
        // Start inside the box (the warm start's shifted plan may violate this step's first-move bounds).
        if (std::isfinite(c_.lb_[i])) v = std::max(v, c_.lb_[i]);
        if (std::isfinite(c_.ub_[i])) v = std::min(v, c_.ub_[i]);
        x[i] = v;
      }
    }
    if (init_z) {
      if (!init_zl || !init_zu) return false;
      for (Index i = 0; i < n; ++i) {
        z_L[i] = (*init_zl)[i];
        z_U[i] = (*init_zu)[i];
      }
    }
    if (init_lambda) {
      if (!this->init_lambda) return false;
      for (Index k = 0; k < m; ++k) lambda[k] = (*this->init_lambda)[k];
    }
    return true;
  }
  bool eval_f(Index n, const Number* x, bool, Number& f) override {
    f = evaluate(VectorXd(Eigen::Map<const VectorXd>(x, n)), nullptr, nullptr);
    return std::isfinite(f);
  }
  bool eval_grad_f(Index n, const Number* x, bool, Number* g) override {
    VectorXd grad;
    evaluate(VectorXd(Eigen::Map<const VectorXd>(x, n)), &grad, nullptr);
    Eigen::Map<VectorXd>(g, n) = grad;
    return grad.allFinite();
  }
  bool eval_g(Index, const Number* x, bool, Index m, Number* g) override {
    for (Index k = 0; k < m; ++k) {
      const auto& row = c_.rate_rows_[static_cast<std::size_t>(k)];
      g[k] = x[2 * row[1] + row[0]] - x[2 * (row[1] - 1) + row[0]];
    }
    return true;
  }
  bool eval_jac_g(Index, const Number*, bool, Index m, Index, Index* irow, Index* jcol, Number* values) override {
    for (Index k = 0; k < m; ++k) {
      const auto& row = c_.rate_rows_[static_cast<std::size_t>(k)];
      if (values) {
        values[2 * k] = 1.0;
        values[2 * k + 1] = -1.0;
      } else {
        irow[2 * k] = irow[2 * k + 1] = k;
        jcol[2 * k] = 2 * row[1] + row[0];
        jcol[2 * k + 1] = 2 * (row[1] - 1) + row[0];
      }
    }
    return true;
  }
  bool eval_h(Index n, const Number* x, bool, Number obj_factor, Index, const Number*, bool, Index, Index* irow,
              Index* jcol, Number* values) override {
    if (!values) {
      Index e = 0;
      for (Index i = 0; i < n; ++i)
        for (Index j = 0; j <= i; ++j, ++e) {
          irow[e] = i;
          jcol[e] = j;
        }
      return true;
    }
    // The constraints are linear: the Lagrangian's Hessian is the cost's (Gauss-Newton here).
    VectorXd grad;
    evaluate(VectorXd(Eigen::Map<const VectorXd>(x, n)), &grad, &hess_);
    Index e = 0;
    for (Index i = 0; i < n; ++i)
      for (Index j = 0; j <= i; ++j, ++e) values[e] = obj_factor * hess_(i, j);
    return hess_.allFinite();
  }
  bool intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number, Number, Number, Number, Number,
                             Number, Index, const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities*) override {
    if (has_deadline && std::chrono::steady_clock::now() >= deadline) {
      timed_out = true;
      return false;
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x, const Number* z_L, const Number* z_U,
                         Index m, const Number* g, const Number* lambda, Number obj_value, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    NmpcSolution& s = c_.sol_;
    s.ipopt_status = static_cast<int>(status);
    s.objective = obj_value;
    s.du = Eigen::Map<const VectorXd>(x, n);
    s.z_L = Eigen::Map<const VectorXd>(z_L, n);
    s.z_U = Eigen::Map<const VectorXd>(z_U, n);
    s.lambda = Eigen::Map<const VectorXd>(lambda, m);
    s.g = Eigen::Map<const VectorXd>(g, m);
    s.lb.resize(n);
    s.ub.resize(n);
    s.gl.resize(m);
    s.gu.resize(m);
    get_bounds_info(n, s.lb.data(), s.ub.data(), m, s.gl.data(), s.gu.data());
  }

 private:
  NmpcController& c_;
  bool cached_ = false, cache_sens_ = false;
  VectorXd cache_du_;
  MatrixXd sE_, hess_;
};

struct NmpcController::Ipopt {
  ::Ipopt::SmartPtr<::Ipopt::IpoptApplication> app;
  ::Ipopt::SmartPtr<NmpcNlp> nlp;
  bool first = true;
};

NmpcController::NmpcController(const ControllerContext& ctx, const NmpcConfig& cfg, const LmiControllerConfig& fb)
    : ctx_(ctx),
      cfg_(cfg),
      T_(ctx.model.T),
      d_(ctx.model.d),
      u_trim_(ctx.model.u_trim),
      pred_(ctx.params, ctx.model.T, ctx.model.d, cfg.horizon, cfg.substeps, cfg.contact_smoothing) {
  if (cfg_.horizon < d_)
    throw std::invalid_argument("nmpc: mpc.nmpc.horizon must be >= the delay d = " + std::to_string(d_) +
                                " (the terminal weight is on e(k+N), ..., e(k+N-d))");
  if (std::fabs(ctx.params.tau() - d_ * T_) > 1e-9 * T_)
    throw std::invalid_argument("nmpc: the delay tau = L/V must be d control periods");
  Vec2 tau;
  for (int c = 0; c < 2; ++c) {
    const auto& l = ctx_.limits.channel[static_cast<std::size_t>(c)];
    tau[c] = l.time_constant_s;
    if (l.travel_limit && !(l.travel_min_rad < l.travel_max_rad))
      throw std::invalid_argument("nmpc: travel range of channel " + std::to_string(c) + " is empty");
    if (l.rate_limit && !(l.rate_max_rad_s > 0.0))
      throw std::invalid_argument("nmpc: rate limit of channel " + std::to_string(c) + " must be > 0");
  }
  pred_.setActuatorLag(tau);  // throws on a negative or non-finite lag
  // Terminal weight: the DARE of the in-cavity delay-augmented model (lmpc's `riccati`), or Q on e(k+N).
  const int na = 4 * (d_ + 1);
  MatrixXd Q = MatrixXd::Zero(na, na);
  Q.topLeftCorner(4, 4) = cfg_.q_weights.asDiagonal();
  P_ = Q;
  if (cfg_.terminal_weight == "riccati") {
    MatrixXd Aa, Ba;
    delayAugmentedModel(ctx_.model, designVertexIndex(ctx_.model, -1, "nmpc"), Aa, Ba);
    P_ = solveDiscreteRiccati(Aa, Ba, Q, MatrixXd(cfg_.r_weights.asDiagonal())).P;
    P_ = 0.5 * (P_ + P_.transpose()).eval();
  }
  for (int j = 1; j < cfg_.horizon; ++j)
    for (int c = 0; c < 2; ++c)
      if (ctx_.limits.channel[static_cast<std::size_t>(c)].rate_limit) rate_rows_.push_back({c, j});
  LmiControllerConfig fcfg = fb;
  fcfg.time_budget_ms = 0.0;  // designed once at construction; its step is a fixed law
  fallback_ = std::make_unique<LmiController>(LmiController::Kind::kSfc, ctx_, fcfg);

  ipopt_ = std::make_unique<Ipopt>();
  ipopt_->app = IpoptApplicationFactory();
  auto& o = *ipopt_->app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetNumericValue("tol", cfg_.tolerance);
  // One iterate below acceptable_tol ends the solve (Ipopt's default waits for 15 in a row): in the
  // transient the Gauss-Newton steps converge linearly, and the last digits cost iterations.
  o.SetNumericValue("acceptable_tol", cfg_.acceptable_tolerance);
  o.SetIntegerValue("acceptable_iter", 1);
  o.SetIntegerValue("max_iter", cfg_.max_iterations);
  o.SetStringValue("hessian_approximation", cfg_.hessian == "gauss-newton" ? "exact" : "limited-memory");
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  o.SetStringValue("linear_solver", "mumps");
  o.SetStringValue("mu_strategy", cfg_.mu_strategy);
  // MUMPS on a 2N + rate-rows system: its permuting scaling (MC64) and scaling cost more than the
  // factorisation (measured: p50 step 1.8 -> 1.1 ms), and its default 1000 % workspace reserve is
  // allocated on every factorisation.
  o.SetIntegerValue("mumps_permuting_scaling", 0);
  o.SetIntegerValue("mumps_scaling", 0);
  o.SetIntegerValue("mumps_mem_percent", 5);
  if (ipopt_->app->Initialize() != ::Ipopt::Solve_Succeeded) throw std::runtime_error("nmpc: Ipopt failed to start");
  ipopt_->nlp = new NmpcNlp(*this);
  lb_ = VectorXd::Constant(2 * cfg_.horizon, -std::numeric_limits<double>::infinity());
  ub_ = VectorXd::Constant(2 * cfg_.horizon, std::numeric_limits<double>::infinity());
  reset();
}

NmpcController::~NmpcController() = default;

void NmpcController::reset() {
  past_.clear();
  has_prev_ = false;
  steps_ = 0;
  last_u_ = u_trim_;
  last_y_ = u_trim_;  // the actuator starts at trim
  plan_.resize(0);
  plan_zl_.resize(0);
  plan_zu_.resize(0);
  plan_lambda_.resize(0);
  sol_ = NmpcSolution{};
  fallback_->reset();
}

void NmpcController::setBounds() {
  const double inf = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 2; ++c) {
    const auto& l = ctx_.limits.channel[static_cast<std::size_t>(c)];
    const double trim = u_trim_[c];
    const double lo = l.travel_limit ? l.travel_min_rad - trim : -inf;
    const double hi = l.travel_limit ? l.travel_max_rad - trim : inf;
    for (int j = 0; j < cfg_.horizon; ++j) {
      lb_[2 * j + c] = lo;
      ub_[2 * j + c] = hi;
    }
    lo0_[c] = lo;
    hi0_[c] = hi;
    if (l.rate_limit) {
      const double prev = last_u_[c] - trim, step = l.rate_max_rad_s * T_;
      lo0_[c] = std::max(lo, prev - step);
      hi0_[c] = std::min(hi, prev + step);
    }
    lb_[c] = lo0_[c];
    ub_[c] = hi0_[c];
  }
}

// The bench's actuator model (scv::hil::ActuatorModel::step) at the bench tick T, on the estimate:
// travel clamp of the target, first-order lag, rate clamp, travel clamp, in that order.
Vec2 NmpcController::actuatorStep(const Vec2& y0, const Vec2& u) const {
  if (!pred_.hasLag()) return u;
  Vec2 y = y0;
  for (int c = 0; c < 2; ++c) {
    const auto& l = ctx_.limits.channel[static_cast<std::size_t>(c)];
    if (!std::isfinite(u[c])) continue;  // the actuator holds its position
    double target = u[c];
    if (l.travel_limit) target = std::clamp(target, l.travel_min_rad, l.travel_max_rad);
    double next = l.time_constant_s > 0.0 ? y[c] - std::expm1(-T_ / l.time_constant_s) * (target - y[c]) : target;
    if (l.rate_limit) {
      const double max_delta = l.rate_max_rad_s * T_;
      if (std::abs(next - y[c]) > max_delta) next = y[c] + std::copysign(max_delta, next - y[c]);
    }
    if (l.travel_limit) next = std::clamp(next, l.travel_min_rad, l.travel_max_rad);
    y[c] = next;
  }
  return y;
}

Eigen::Vector2d NmpcController::clipFirstMove(Eigen::Vector2d du) const {
  for (int c = 0; c < 2; ++c) du[c] = std::clamp(du[c], lo0_[c], hi0_[c]);
  return du;
}

double NmpcController::cost(const VectorXd& du, VectorXd* grad, MatrixXd* hess) {
  ipopt_->nlp->invalidate();
  const double J = ipopt_->nlp->evaluate(du, grad, hess);
  ipopt_->nlp->invalidate();
  return J;
}

ControlOutput NmpcController::step(const ControlInput& in) {
  const StepTimer timer;
  const auto t0 = std::chrono::steady_clock::now();
  ControlOutput out;
  // The fallback law runs every step so that its own history of e(k - d) stays aligned.
  const ControlOutput fb = fallback_->step(in);
  Vec4 x = in.x;
  const bool valid = in.x.allFinite() && in.x_ref.allFinite();
  if (!valid) {
    out.u = last_u_;
    out.status = ControllerStatus::kInvalidInput;
    if (!has_prev_) return timer.done(out);
    // Keep the delay alignment: the rejected sample is replaced by the prediction of the last period.
    const NmpcPredictor::Period rec = pred_.simulatePeriod(prev_x_, last_y_, past_.front());
    past_.erase(past_.begin());
    past_.push_back(rec);
    prev_x_ = rec.x.back();
    last_y_ = actuatorStep(last_y_, out.u);  // the bench applies the held command
    ++steps_;
    return timer.done(out);
  }
  // Past periods k-d..k-1: the last period re-integrated from its measured start with the command
  // applied over it (its delayed period is the oldest kept); before t = 0 the initial state held.
  if (!has_prev_) {
    past_.assign(static_cast<std::size_t>(d_), pred_.constantPeriod(x));
  } else {
    NmpcPredictor::Period rec = pred_.simulatePeriod(prev_x_, last_y_, past_.front());
    past_.erase(past_.begin());
    past_.push_back(std::move(rec));
  }
  x_ = x;
  xref_ = in.x_ref;
  setBounds();

  const int n = 2 * cfg_.horizon;
  Eigen::Vector2d du = Eigen::Vector2d::Zero();
  bool infeasible = false;
  for (int c = 0; c < 2; ++c) infeasible = infeasible || lo0_[c] > hi0_[c];
  bool solved = false, timed_out = false;
  if (!infeasible) {
    NmpcNlp& nlp = *ipopt_->nlp;
    nlp.invalidate();
    double budget = cfg_.time_budget_ms;
    if (budget > 0.0 && in.time_left_ms > 0.0) budget = std::min(budget, in.time_left_ms);
    nlp.has_deadline = budget > 0.0;
    nlp.deadline = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double, std::milli>(budget));
    nlp.timed_out = false;
    VectorXd x_init, zl, zu, lam;
    const bool warm = cfg_.warm_start && plan_.size() == n;
    nlp.init_x = nullptr;
    nlp.init_zl = nlp.init_zu = nlp.init_lambda = nullptr;
    if (warm) {
      // The previous plan shifted by one step (its last move repeated), and its multipliers likewise.
      auto shift = [](const VectorXd& v, int blk) {
        VectorXd s(v.size());
        if (v.size() == 0) return s;
        s.head(v.size() - blk) = v.tail(v.size() - blk);
        s.tail(blk) = v.tail(blk);
        return s;
      };
      x_init = shift(plan_, 2);
      nlp.init_x = &x_init;
      const int nch = static_cast<int>(rate_rows_.size()) / std::max(1, cfg_.horizon - 1);
      if (plan_zl_.size() == n && plan_lambda_.size() == static_cast<Eigen::Index>(rate_rows_.size())) {
        zl = shift(plan_zl_, 2);
        zu = shift(plan_zu_, 2);
        lam = shift(plan_lambda_, nch);
        nlp.init_zl = &zl;
        nlp.init_zu = &zu;
        nlp.init_lambda = &lam;
      }
    }
    // Warm (the shifted multipliers as well: warm_start_init_point, a small mu_init) or cold start; a
    // change of mode changes Ipopt's options, and the algorithm is then rebuilt (OptimizeTNLP).
    const bool dual_warm = nlp.init_zl != nullptr;
    if (dual_warm != dual_warm_ || ipopt_->first) {
      auto& o = *ipopt_->app->Options();
      o.SetStringValue("warm_start_init_point", dual_warm ? "yes" : "no");
      o.SetNumericValue("mu_init", dual_warm ? 1e-4 : 0.1);
      o.SetNumericValue("warm_start_bound_push", 1e-6);
      o.SetNumericValue("warm_start_mult_bound_push", 1e-6);
      dual_warm_ = dual_warm;
      ipopt_->first = true;
    }
    sol_ = NmpcSolution{};
    // The first solve builds Ipopt's algorithm objects; later ones reuse them (ReOptimizeTNLP: the
    // same problem structure), which saves most of Ipopt's fixed cost per call.
    const ::Ipopt::ApplicationReturnStatus st =
        ipopt_->first ? ipopt_->app->OptimizeTNLP(ipopt_->nlp) : ipopt_->app->ReOptimizeTNLP(ipopt_->nlp);
    ipopt_->first = false;
    sol_.iterations = ::Ipopt::IsValid(ipopt_->app->Statistics()) ? ipopt_->app->Statistics()->IterationCount() : 0;
    out.iterations = sol_.iterations;
    timed_out = nlp.timed_out;
    if ((st == ::Ipopt::Solve_Succeeded || st == ::Ipopt::Solved_To_Acceptable_Level) && sol_.du.size() == n &&
        sol_.du.allFinite()) {
      // The interior point stops inside its bounds up to Ipopt's bound relaxation (1e-8 relative):
      // a first move further out than 1e-6 rad is not accepted.
      const Eigen::Vector2d d0 = sol_.du.head<2>();
      bool inside = true;
      for (int c = 0; c < 2; ++c) inside = inside && d0[c] >= lo0_[c] - 1e-6 && d0[c] <= hi0_[c] + 1e-6;
      if (inside) {
        solved = true;
        du = clipFirstMove(d0);
        plan_ = sol_.du;
        plan_zl_ = sol_.z_L;
        plan_zu_ = sol_.z_U;
        plan_lambda_ = sol_.lambda;
      }
    }
  }
  if (solved) {
    out.status = steps_ < d_ ? ControllerStatus::kNotReady : ControllerStatus::kOk;
  } else {
    if (infeasible) {
      // No first move satisfies both travel and rate: toward the travel range as fast as the rate allows.
      for (int c = 0; c < 2; ++c) {
        const auto& l = ctx_.limits.channel[static_cast<std::size_t>(c)];
        const double prev = last_u_[c] - u_trim_[c], stp = l.rate_max_rad_s * T_;
        du[c] = lo0_[c] > hi0_[c]
                    ? std::clamp(std::clamp(prev, l.travel_min_rad - u_trim_[c], l.travel_max_rad - u_trim_[c]),
                                 prev - stp, prev + stp)
                    : std::clamp(fb.u[c] - u_trim_[c], lo0_[c], hi0_[c]);
      }
      out.status = ControllerStatus::kInfeasible;
    } else {
      // The LMI terminal law, clipped to this step's travel and rate bounds; with `timeout_reaction:
      // iterate` a budget stop applies Ipopt's last iterate instead (feasible: inside the box, and
      // clipped like a solution), when it is finite.
      const Eigen::Vector2d dfb = fb.u.allFinite() ? Eigen::Vector2d(fb.u - u_trim_) : Eigen::Vector2d::Zero();
      du = clipFirstMove(dfb);
      if (timed_out && cfg_.timeout_reaction == "iterate" && sol_.du.size() == n && sol_.du.allFinite())
        du = clipFirstMove(sol_.du.head<2>());
      out.status = timed_out ? ControllerStatus::kTimeout : ControllerStatus::kFallback;
    }
    // The next warm start: Ipopt's last iterate when it returned one (a timeout or the iteration cap
    // stops it part-way, usually closer to this step's optimum than the last plan), else the last
    // plan shifted again; its first move the one applied, the multipliers kept with it.
    const int m = static_cast<int>(rate_rows_.size());
    const bool iterate = !infeasible && sol_.du.size() == n && sol_.du.allFinite() && sol_.z_L.allFinite() &&
                         sol_.z_U.allFinite() && sol_.lambda.size() == m && sol_.lambda.allFinite();
    if (iterate) {
      plan_ = sol_.du;
      plan_zl_ = sol_.z_L;
      plan_zu_ = sol_.z_U;
      plan_lambda_ = sol_.lambda;
    } else if (plan_.size() == n) {
      auto shift = [](VectorXd& v, int blk) {
        if (v.size() > blk) v.head(v.size() - blk) = v.tail(v.size() - blk).eval();
      };
      const int nch = m / std::max(1, cfg_.horizon - 1);
      shift(plan_, 2);
      shift(plan_zl_, 2);
      shift(plan_zu_, 2);
      shift(plan_lambda_, nch);
    }
    if (plan_.size() == n) plan_.head<2>() = du;
  }
  Eigen::Vector2d u = u_trim_ + du;
  // The bounds hold on the absolute command as the actuator checks them, |u(k) - u(k-1)| <= rate T
  // (the move is kept 1e-12 relative inside: u_trim + du rounds, and a bound met in du could
  // otherwise be exceeded by one ulp).
  for (int c = 0; c < 2; ++c) {
    const auto& l = ctx_.limits.channel[static_cast<std::size_t>(c)];
    if (l.travel_limit && !infeasible) u[c] = std::clamp(u[c], l.travel_min_rad, l.travel_max_rad);
    if (l.rate_limit) {
      const double stp = l.rate_max_rad_s * T_ * (1.0 - 1e-12);
      u[c] = std::clamp(u[c], last_u_[c] - stp, last_u_[c] + stp);
    }
  }
  out.u = u.allFinite() ? u : last_u_;
  last_u_ = out.u;
  last_y_ = actuatorStep(last_y_, out.u);
  prev_x_ = x_;
  has_prev_ = true;
  ++steps_;
  return timer.done(out);
}

}  // namespace scv::control
