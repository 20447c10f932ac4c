#pragma once
// Planing force of the transom on the cavity wall (paper eqs. 3-6, corrected as in docs/model.md),
// from the current state x(t) and the delayed state x(t - tau).
#include "scv/model/cavity.hpp"
#include "scv/model/discrete_model.hpp"

namespace scv::model {

// Values are part of the CSV/IDL contract: 1 bottom, -1 top, 0 inside.
enum class Contact : int { kInside = 0, kBottom = 1, kTop = -1 };

struct PlaningState {
  Contact contact = Contact::kInside;
  double gamma3 = 0.0;     // z + L theta - z(t - tau), m (transom offset from the delayed cavity centre)
  double h = 0.0;          // immersion depth h' (normalised by R), 0 inside
  double alpha = 0.0;      // immersion angle alpha_p, rad, 0 inside
  double gamma1 = 0.0;     // (1+h')/(1+2h') (1 - (R'/(R'+h'))^2)
  double force_N = 0.0;    // planing force, N (positive down)
  double force_hat = 0.0;  // force_N / (pi rho m R^2 L): what enters M0 [dw/dt; dq/dt] as [1; L]
  double pi1 = 0.0;        // V^2 gamma1 / (mL)
  double pi2 = 0.0;        // gamma2 / gamma3
  double pi3 = 0.0;        // pi1 pi2
};

struct PlaningGeometry {
  double R = 0.0, L = 0.0, V = 0.0, m = 0.0, rho = 0.0;
  double Rc = 0.0, Rc_dot = 0.0;
};
PlaningGeometry planingGeometry(const VehicleParams& p, const Cavity& c);

// gamma1(h') for R' = (Rc - R)/R.
double planingGamma1(double h, double Rprime);

// The planing state for x = x(t) and xd = x(t - tau).
PlaningState planingForce(const PlaningGeometry& g, const Vec4& x, const Vec4& xd);

}  // namespace scv::model
