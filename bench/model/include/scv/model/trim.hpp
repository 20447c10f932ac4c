#pragma once
// Nonlinear trim: steady flight at a requested depth rate (and optionally pitch), solved with Ipopt
// on the full nonlinear right-hand side (planing force included when the trim is in contact).
// Steady flight means q = 0, theta constant, dw/dt = dq/dt = 0 and dz/dt = depth_rate, so
// x(t - tau) = x(t) - [depth_rate tau, 0, 0, 0].
#include <optional>
#include <string>

#include "scv/model/dynamics.hpp"

namespace scv::model {

struct TrimRequest {
  double depth_rate = 0.0;      // dz/dt, m/s (positive down)
  std::optional<double> pitch;  // theta, rad; when absent it is free and |u|^2 is minimised
  double max_deflection = 0.5;  // |delta_f|, |delta_c| <= this, rad
  double max_pitch = 0.2;       // |theta| <= this when free, rad
};

struct TrimResult {
  bool converged = false;
  std::string status;  // Ipopt's return status
  int iterations = 0;
  Vec4 x = Vec4::Zero();  // trimmed state at z = 0
  Vec2 u = Vec2::Zero();
  PlaningState planing;   // of the trim (contact, force)
  double residual = 0.0;  // max |dw/dt|, |dq/dt| at the solution (1/s^2 scale)
};

// Throws std::invalid_argument for non-finite requests. Does not throw on solver failure:
// converged = false and status say why.
TrimResult solveTrim(const VehicleDynamics& dynamics, const TrimRequest& request);

// The name of an Ipopt::ApplicationReturnStatus (passed as its int value), e.g. "Solve_Succeeded";
// "Ipopt_Error" for the statuses not named here.
const char* ipoptStatusName(int status);

}  // namespace scv::model
