#pragma once
// The cavity at the transom (planing location): radius Rc and its contraction rate dRc/dt.
#include "scv/model/params.hpp"

namespace scv::model {

struct Cavity {
  double Rc = 0.0;      // cavity radius at the transom, m (after the perturbation factor)
  double Rc_dot = 0.0;  // contraction rate dRc/dt there, m/s (negative: contracting)
  double K1 = 0.0;      // Logvinovich intermediates (0 for a fixed cavity)
  double K2 = 0.0;
};

// Logvinovich independent-expansion formulas as printed in the paper (section II), evaluated at
// x = L behind the cavitator, then scaled by radius_factor / rate_factor. For the Table-1 values:
// Rc = 0.0901755 m, dRc/dt = -3.29655 m/s. Throws std::invalid_argument when the formulas are
// outside their domain (1.92/sigma - 3 <= 0, K1 <= 0, or K2^2 <= 0).
Cavity logvinovichCavity(double Rn, double L, double V, double sigma);
Cavity cavityAtTransom(const VehicleParams& p);

}  // namespace scv::model
