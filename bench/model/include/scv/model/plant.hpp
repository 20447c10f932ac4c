#pragma once
// The vehicle as a steppable plant: the nonlinear delay dynamics integrated by DelayRk4 with the
// actuator deflections held over each step. Used by `scvbench simulate` and the plant service.
//
//   VehiclePlant plant(params);            // t = 0, x = 0, cruising trimmed before t = 0
//   plant.step(u);                         // advance one params.dt with u held
//   plant.state(); plant.lastPlaning();    // state and planing force (N), contact, h', pi1, pi3 at t
#include <memory>

#include "scv/model/delay_rk4.hpp"
#include "scv/model/dynamics.hpp"

namespace scv::model {

class VehiclePlant {
 public:
  // x0: state at t = 0; the vehicle is taken to have cruised at x0 before t = 0 (the default x0 = 0
  // is the trimmed cruise of the paper). history_span_s: longest delay L/V that setSpeed() may
  // later ask for (default 1 s, i.e. V >= L/1 s).
  explicit VehiclePlant(const VehicleParams& params, const Vec4& x0 = Vec4::Zero(), double history_span_s = 1.0);

  // Advances one step of params().dt with u = [delta_f, delta_c] (rad, absolute) held; returns the new
  // state. Throws std::invalid_argument for non-finite u.
  const Vec4& step(const Vec2& u);

  double time() const { return integ_.time(); }
  long steps() const { return integ_.steps(); }
  const Vec4& state() const { return integ_.state(); }
  Vec4 delayedState() const { return integ_.delayedState(); }  // x(t - tau)
  // Planing state of the current (x(t), x(t - tau)): contact, h', alpha, force in N, pi1, pi2, pi3.
  const PlaningState& lastPlaning() const { return planing_; }
  const Vec2& lastInput() const { return u_; }
  double dt() const { return integ_.step(); }
  double tau() const { return integ_.delay(); }
  const VehicleParams& params() const { return dyn_.params(); }
  const VehicleDynamics& dynamics() const { return dyn_; }

  // Fault injection, effective from the next step:
  void setExternalLoad(const ExternalLoad& load);
  // New forward speed (m/s): tau = L/V follows, the cavity is recomputed (Logvinovich dRc/dt is
  // proportional to V). Throws std::invalid_argument if V <= 0 or tau leaves [dt, history span].
  void setSpeed(double V);
  // New cavity radius perturbation factor (multiplies Rc); must keep Rc > R.
  void setRadiusFactor(double factor);

 private:
  void rebuild(const VehicleParams& p);
  VehicleDynamics dyn_;
  DelayRk4<4> integ_;
  Vec2 u_ = Vec2::Zero();
  bool have_u_ = false;
  PlaningState planing_;
};

}  // namespace scv::model
