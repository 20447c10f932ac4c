#include "scv/model/cavity.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace scv::model {

Cavity logvinovichCavity(double Rn, double L, double V, double sigma) {
  const double a = 1.92 / sigma - 3.0;
  if (!(a > 0)) throw std::invalid_argument("Logvinovich formulas need 1.92/sigma - 3 > 0 (sigma < 0.64)");
  Cavity c;
  c.K1 = L / Rn / a - 1.0;
  if (!(c.K1 > 0))
    throw std::invalid_argument("Logvinovich formulas need K1 = L/Rn/(1.92/sigma - 3) - 1 > 0 (got " +
                                std::to_string(c.K1) + "): the transom is ahead of the cavity's widest section");
  const double b = 1.0 - 4.5 * sigma / (1.0 + sigma);
  const double k2sq = 1.0 - b * std::pow(c.K1, 40.0 / 17.0);
  if (!(k2sq > 0))
    throw std::invalid_argument("Logvinovich formulas need K2^2 = 1 - (1 - 4.5 sigma/(1+sigma)) K1^(40/17) > 0 (got " +
                                std::to_string(k2sq) + "): the cavity has closed before the transom");
  c.K2 = std::sqrt(k2sq);
  const double s = std::sqrt(0.82 * (1.0 + sigma) / sigma);
  c.Rc = Rn * s * c.K2;
  c.Rc_dot = -20.0 * s * V * (b * std::pow(c.K1, 23.0 / 17.0)) / (17.0 * c.K2 * a);
  return c;
}

Cavity cavityAtTransom(const VehicleParams& p) {
  Cavity c;
  if (p.cavity_model == CavityModel::kLogvinovich) {
    c = logvinovichCavity(p.Rn, p.L, p.V, p.sigma);
  } else {
    c.Rc = p.Rc_fixed;
    c.Rc_dot = p.Rc_dot_fixed;
  }
  c.Rc *= p.radius_factor;
  c.Rc_dot *= p.rate_factor;
  return c;
}

}  // namespace scv::model
