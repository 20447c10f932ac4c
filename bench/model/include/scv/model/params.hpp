#pragma once
// Vehicle parameters (the paper's Table 1) and the model/integrator settings, read from
// config/vehicle.yaml. Every key is validated; see docs/model.md for the key list.
#include <string>
#include <vector>

namespace YAML {
class Node;
}

namespace scv::model {

enum class ModelVariant {
  kCorrected,  // equations re-derived from rigid-body mechanics (docs/model.md), the default
  kAsPrinted,  // the paper's eq. 10 numbers exactly as printed (for comparison only)
};
const char* toString(ModelVariant v);

// What the plant integrates (the controllers' LPV model is unaffected).
enum class PlantModel {
  kNonlinear,  // the nonlinear delay dynamics with the physical planing force (default)
  // The LPV form dx/dt = A(pi) x + Ad(pi) x(t - tau) + B u + G with pi1, pi3 frozen at
  // frozen_pi1, frozen_pi3 for the whole run: the paper's Fig. 5 "plant frozen at the maximum and
  // at the minimum parameters" (the planing term then acts whether or not the transom touches).
  kFrozenLpv,
};
const char* toString(PlantModel v);

enum class CavityModel {
  kLogvinovich,  // Rc and dRc/dt at the transom from the Logvinovich formulas (default)
  kFixed,        // Rc and dRc/dt given directly (cavity.Rc, cavity.Rc_dot)
};

struct VehicleParams {
  // Table 1.
  double g = 9.81;      // m/s^2
  double m = 2.0;       // density ratio vehicle/water
  double n = 0.5;       // fin effectiveness
  double Rn = 0.0191;   // cavitator radius, m
  double R = 0.0508;    // vehicle radius, m
  double L = 1.8;       // vehicle length, m
  double V = 75.0;      // forward speed, m/s
  double sigma = 0.03;  // cavitation number
  double Cx0 = 0.82;    // cavitator drag coefficient at zero incidence
  double rho = 1000.0;  // water density, kg/m^3

  // Cavity at the transom.
  CavityModel cavity_model = CavityModel::kLogvinovich;
  double Rc_fixed = 0.0902;       // m, used when cavity_model == kFixed (Table 1 value)
  double Rc_dot_fixed = -3.2965;  // m/s, used when cavity_model == kFixed (Table 1 value)
  double radius_factor = 1.0;     // multiplies Rc (the paper's +/-20 % perturbation: 0.8 / 1.2)
  double rate_factor = 1.0;       // multiplies dRc/dt

  ModelVariant variant = ModelVariant::kCorrected;
  PlantModel plant = PlantModel::kNonlinear;  // model.plant
  double frozen_pi1 = 0.0, frozen_pi3 = 0.0;  // model.frozen_pi1 / frozen_pi3 (kFrozenLpv only), >= 0

  // Polytope box of the LPV parameters (default: the paper's box).
  double pi1_min = 0.0, pi1_max = 865.625;
  double pi3_min = 0.0, pi3_max = 1416.35;

  double dt = 0.0005;  // integrator step, s

  std::string source = "<defaults>";  // where the values came from (for messages)

  double tau() const { return L / V; }  // advection delay, s
};

// Reads the whole vehicle config (root keys: vehicle, cavity, model, polytope, integrator), applies
// `--set key=value` overrides (e.g. "vehicle.V=60"), validates everything and rejects unknown keys.
// Errors: scv::common::ConfigError naming file, key, line and reason.
VehicleParams loadVehicleParams(const std::string& path, const std::vector<std::string>& overrides = {});
// Same from an already parsed document (file is used in messages only).
VehicleParams vehicleParamsFromYaml(const YAML::Node& root, const std::string& file);

// Checks the cross-key constraints of a programmatically built parameter set (the loader calls the
// same checks with key names and lines). Throws std::invalid_argument with the reason.
void validateVehicleParams(const VehicleParams& p);

}  // namespace scv::model
