#include "scv/model/plant.hpp"

#include <cmath>
#include <stdexcept>

namespace scv::model {

VehiclePlant::VehiclePlant(const VehicleParams& params, const Vec4& x0, double history_span_s)
    : dyn_(params), integ_(params.dt, params.tau(), 0.0, x0, x0, std::max(history_span_s, params.tau())) {
  planing_ = dyn_.planing(integ_.state(), integ_.delayedState());
}

const Vec4& VehiclePlant::step(const Vec2& u) {
  if (!u.allFinite()) throw std::invalid_argument("VehiclePlant::step: non-finite actuator deflection");
  if (!have_u_ || u != u_) integ_.invalidateDerivative();
  u_ = u;
  have_u_ = true;
  const auto f = [this](double, const Vec4& x, const Vec4& xd) { return dyn_.rhs(x, xd, u_); };
  integ_.step(f);
  planing_ = dyn_.planing(integ_.state(), integ_.delayedState());
  return integ_.state();
}

void VehiclePlant::setExternalLoad(const ExternalLoad& load) {
  if (!std::isfinite(load.force_N) || !std::isfinite(load.moment_Nm) || !std::isfinite(load.arm_m))
    throw std::invalid_argument("VehiclePlant::setExternalLoad: non-finite load");
  dyn_.setExternalLoad(load);
  integ_.invalidateDerivative();
}

void VehiclePlant::rebuild(const VehicleParams& p) {
  const ExternalLoad load = dyn_.externalLoad();
  VehicleDynamics d(p);      // validates (throws std::invalid_argument, plant unchanged)
  integ_.setDelay(p.tau());  // throws if outside [dt, span], before anything changed
  d.setExternalLoad(load);
  dyn_ = d;
  integ_.invalidateDerivative();
}

void VehiclePlant::setSpeed(double V) {
  if (!(std::isfinite(V) && V > 0)) throw std::invalid_argument("VehiclePlant::setSpeed: V must be > 0");
  VehicleParams p = dyn_.params();
  p.V = V;
  const double old_tau = integ_.delay();
  try {
    rebuild(p);
  } catch (...) {
    integ_.setDelay(old_tau);
    throw;
  }
}

void VehiclePlant::setRadiusFactor(double factor) {
  if (!(std::isfinite(factor) && factor > 0))
    throw std::invalid_argument("VehiclePlant::setRadiusFactor: factor must be > 0");
  VehicleParams p = dyn_.params();
  p.radius_factor = factor;
  rebuild(p);
}

}  // namespace scv::model
