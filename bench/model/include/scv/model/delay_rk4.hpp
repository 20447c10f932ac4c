#pragma once
// Fixed-step classical RK4 for delay differential equations x'(t) = f(t, x(t), x(t - tau)).
// The delayed values at the intermediate stages (t + h/2 - tau, t + h - tau) are interpolated from
// the accepted steps with cubic Hermite polynomials built from the stored values AND derivatives,
// so the interpolation error is O(h^4) and the scheme keeps its 4th order (a linear interpolant
// would cap it at 2nd order). Each stored interval carries the derivative that held on it at both
// ends (right derivative at its start, left derivative at its end), so a piecewise-constant input
// that jumps at a step boundary does not corrupt the interpolant. Requires tau >= h, so every
// delayed time is in the past (or at the current step's start).
#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace scv::model {

template <int N>
class StateHistory {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;

  // Uniform grid t_k = t0 + k h. Before t0 the state is `pre` (constant, derivative 0).
  // `span` is how far back (s) queries may reach; older steps are overwritten.
  StateHistory(double t0, double h, const Vec& pre, double span)
      : t0_(t0), h_(h), pre_(pre), cap_(static_cast<std::size_t>(std::ceil(span / h)) + 4), buf_(cap_) {
    if (!(h > 0)) throw std::invalid_argument("StateHistory: step must be > 0");
  }

  // Appends grid point k = count(): value x, right derivative fplus (valid on [t_k, t_{k+1}]).
  void push(const Vec& x, const Vec& fplus) {
    Point& p = buf_[count_ % cap_];
    p.x = x;
    p.fplus = fplus;
    p.fminus = fplus;
    ++count_;
  }
  // Left derivative at the newest point (the derivative that held at the end of the last interval).
  void setLastLeftDerivative(const Vec& fminus) { buf_[(count_ - 1) % cap_].fminus = fminus; }
  // Right derivative at the newest point (once the next interval's input is known).
  void setLastRightDerivative(const Vec& fplus) { buf_[(count_ - 1) % cap_].fplus = fplus; }

  std::size_t count() const { return count_; }
  double step() const { return h_; }
  double t0() const { return t0_; }
  double span() const { return (cap_ - 4) * h_; }
  double newestTime() const { return t0_ + (count_ - 1) * h_; }
  const Vec& newest() const { return buf_[(count_ - 1) % cap_].x; }

  // x(t) for t <= newest time: the prehistory before t0, else Hermite interpolation.
  Vec at(double t) const {
    if (t <= t0_ || count_ == 0) return pre_;
    const double s = (t - t0_) / h_;
    const double newest = static_cast<double>(count_ - 1);
    if (s > newest + 1e-9) throw std::out_of_range("StateHistory: query after the newest step");
    std::size_t k = static_cast<std::size_t>(std::floor(s));
    if (k >= count_ - 1) {
      if (s >= newest - 1e-12) return buf_[(count_ - 1) % cap_].x;  // at the newest point (within round-off)
      k = count_ - 2;
    }
    if (count_ - 1 - k >= cap_ - 1) throw std::out_of_range("StateHistory: query older than the kept history");
    const Point& a = buf_[k % cap_];
    const Point& b = buf_[(k + 1) % cap_];
    const double u = s - static_cast<double>(k);
    const double u2 = u * u, u3 = u2 * u;
    const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
    return h00 * a.x + (h10 * h_) * a.fplus + h01 * b.x + (h11 * h_) * b.fminus;
  }

 private:
  struct Point {
    Vec x, fplus, fminus;
  };
  double t0_, h_;
  Vec pre_;
  std::size_t cap_;
  std::vector<Point> buf_;
  std::size_t count_ = 0;
};

// f: Vec f(double t, const Vec& x, const Vec& x_delayed).
template <int N>
class DelayRk4 {
 public:
  using Vec = Eigen::Matrix<double, N, 1>;

  // Starts at t0 with x(t0) = x0; before t0, x = pre. span: longest delay that will be queried.
  DelayRk4(double h, double tau, double t0, const Vec& x0, const Vec& pre, double span)
      : h_(h), tau_(tau), hist_(t0, h, pre, std::max(span, tau) + 2 * h), x_(x0) {
    setDelay(tau);
    hist_.push(x0, Vec::Zero());
  }

  // The delay may change between steps (speed changes); it must stay in [h, span].
  void setDelay(double tau) {
    if (!(tau >= h_ * (1 - 1e-12)))
      throw std::invalid_argument("DelayRk4: delay must be >= the step (got tau = " + std::to_string(tau) +
                                  ", h = " + std::to_string(h_) + ")");
    if (tau > hist_.span() + 1e-12) throw std::invalid_argument("DelayRk4: delay longer than the kept history");
    tau_ = tau;
    fresh_k1_ = false;
  }
  // Call when f changes between steps (new input, new parameters): the left derivative stored at
  // the end of the last step no longer equals the next step's first stage.
  void invalidateDerivative() { fresh_k1_ = false; }

  template <class F>
  const Vec& step(F&& f) {
    const double t = time();
    const Vec k1 = fresh_k1_ ? k1_next_ : f(t, x_, hist_.at(t - tau_));
    hist_.setLastRightDerivative(k1);
    const Vec k2 = f(t + 0.5 * h_, x_ + 0.5 * h_ * k1, hist_.at(t + 0.5 * h_ - tau_));
    const Vec k3 = f(t + 0.5 * h_, x_ + 0.5 * h_ * k2, hist_.at(t + 0.5 * h_ - tau_));
    const Vec x1 = x_ + h_ * k3;
    const Vec k4 = f(t + h_, x1, hist_.at(t + h_ - tau_));
    x_ += (h_ / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    ++steps_;
    // The left derivative at the new point, with the same f: closes the Hermite interval and is the
    // next step's k1 unless f changes in between.
    const double t1 = time();
    hist_.push(x_, Vec::Zero());
    k1_next_ = f(t1, x_, hist_.at(t1 - tau_));
    hist_.setLastLeftDerivative(k1_next_);
    hist_.setLastRightDerivative(k1_next_);
    fresh_k1_ = true;
    return x_;
  }

  double time() const { return hist_.t0() + static_cast<double>(steps_) * h_; }
  long steps() const { return steps_; }
  const Vec& state() const { return x_; }
  double step() const { return h_; }
  double delay() const { return tau_; }
  const StateHistory<N>& history() const { return hist_; }
  // x(t - tau) at the current time (what the planing force of the current state uses).
  Vec delayedState() const { return hist_.at(time() - tau_); }

 private:
  double h_, tau_;
  StateHistory<N> hist_;
  Vec x_;
  Vec k1_next_ = Vec::Zero();
  bool fresh_k1_ = false;
  long steps_ = 0;
};

}  // namespace scv::model
