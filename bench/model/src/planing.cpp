#include "scv/model/planing.hpp"

#include <cmath>

namespace scv::model {

PlaningGeometry planingGeometry(const VehicleParams& p, const Cavity& c) {
  return PlaningGeometry{p.R, p.L, p.V, p.m, p.rho, c.Rc, c.Rc_dot};
}

double planingGamma1(double h, double Rprime) {
  const double r = Rprime / (Rprime + h);
  return (1.0 + h) / (1.0 + 2.0 * h) * (1.0 - r * r);
}

PlaningState planingForce(const PlaningGeometry& g, const Vec4& x, const Vec4& xd) {
  PlaningState s;
  s.gamma3 = x(0) + g.L * x(2) - xd(0);
  const double clearance = g.Rc - g.R;  // > 0: validated
  double gamma2 = 0.0;
  if (s.gamma3 > clearance) {
    s.contact = Contact::kBottom;
    s.h = (s.gamma3 - clearance) / g.R;
    // alpha_p = theta - theta(t - tau) + (w(t - tau) - dRc/dt)/V: the paper's eq. 3 divides the
    // pitch terms by V too, which is dimensionally inconsistent (docs/model.md).
    s.alpha = x(2) - xd(2) + (xd(1) - g.Rc_dot) / g.V;
    gamma2 = -g.Rc_dot / g.V;
  } else if (s.gamma3 < -clearance) {
    s.contact = Contact::kTop;
    s.h = (-clearance - s.gamma3) / g.R;
    s.alpha = x(2) - xd(2) + (xd(1) + g.Rc_dot) / g.V;
    gamma2 = g.Rc_dot / g.V;
  } else {
    return s;
  }
  const double Rprime = clearance / g.R;
  s.gamma1 = planingGamma1(s.h, Rprime);
  s.force_N = -M_PI * g.rho * g.R * g.R * g.V * g.V * s.gamma1 * s.alpha;
  s.force_hat = s.force_N / (M_PI * g.rho * g.m * g.R * g.R * g.L);
  s.pi1 = g.V * g.V / (g.m * g.L) * s.gamma1;
  s.pi2 = gamma2 / s.gamma3;
  s.pi3 = s.pi1 * s.pi2;
  return s;
}

}  // namespace scv::model
