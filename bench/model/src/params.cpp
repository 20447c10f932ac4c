#include "scv/model/params.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "scv/common/config.hpp"
#include "scv/model/cavity.hpp"

namespace scv::model {

using scv::common::ConfigReader;

const char* toString(ModelVariant v) { return v == ModelVariant::kCorrected ? "corrected" : "as-printed"; }
const char* toString(PlantModel v) { return v == PlantModel::kNonlinear ? "nonlinear" : "frozen-lpv"; }

namespace {
constexpr double kMaxDelaySteps = 1e6;

std::string num(double v) {
  std::ostringstream os;
  os.precision(9);
  os << v;
  return os.str();
}

// The cross-key checks, reported through `fail(key, reason)` so that the loader can name the key
// and line while validateVehicleParams() reports a plain message.
template <class Fail>
void checkCrossKeys(const VehicleParams& p, Fail&& fail) {
  if (!(p.Rn < p.R))
    fail("vehicle.Rn", "cavitator radius Rn = " + num(p.Rn) + " must be < vehicle radius R = " + num(p.R));
  if (!(p.n <= 1.0)) fail("vehicle.n", "fin effectiveness must be in (0, 1] (got " + num(p.n) + ")");
  Cavity c;
  if (p.cavity_model == CavityModel::kLogvinovich) {
    try {
      c = cavityAtTransom(p);
    } catch (const std::invalid_argument& e) {
      fail("vehicle.sigma",
           std::string(e.what()) + " (sigma = " + num(p.sigma) + ", L = " + num(p.L) + ", Rn = " + num(p.Rn) + ")");
    }
  } else {
    if (!(p.Rc_dot_fixed < 0))
      fail("cavity.Rc_dot", "must be < 0 (the cavity contracts at the transom), got " + num(p.Rc_dot_fixed));
    c = cavityAtTransom(p);
  }
  if (!(c.Rc > p.R)) {
    const char* key = p.cavity_model == CavityModel::kFixed ? "cavity.Rc" : "cavity.radius_factor";
    fail(key, "cavity radius at the transom Rc = " + num(c.Rc) + " m must be > R = " + num(p.R) +
                  " m (the vehicle must fit in the cavity)");
  }
  if (!(p.pi1_min <= p.pi1_max)) fail("polytope.pi1", "lower bound must be <= upper bound");
  if (!(p.pi3_min <= p.pi3_max)) fail("polytope.pi3", "lower bound must be <= upper bound");
  if (p.pi1_min < 0) fail("polytope.pi1", "bounds must be >= 0 (pi1 = V^2 gamma1/(mL) >= 0)");
  if (p.pi3_min < 0) fail("polytope.pi3", "bounds must be >= 0 (pi3 = pi1 pi2 >= 0)");
  if (!(p.dt <= p.tau()))
    fail("integrator.dt", "step " + num(p.dt) + " s must be <= the delay tau = L/V = " + num(p.tau()) +
                              " s (delayed stage values are interpolated from past steps)");
  // The integrator keeps the state of every step over the delay: a step far below tau would ask for
  // more memory than the machine has (std::bad_alloc with no key to blame) or run for days.
  if (p.tau() / p.dt > kMaxDelaySteps)
    fail("integrator.dt", "step " + num(p.dt) + " s is too small: the delay tau = L/V = " + num(p.tau()) +
                              " s would span more than " + num(kMaxDelaySteps) + " integrator steps");
}
}  // namespace

void validateVehicleParams(const VehicleParams& p) {
  auto fail = [](const std::string& key, const std::string& reason) {
    throw std::invalid_argument(key + ": " + reason);
  };
  const auto pos = [&](const char* key, double v) {
    if (!(std::isfinite(v) && v > 0)) fail(key, "must be a finite number > 0 (got " + num(v) + ")");
  };
  pos("vehicle.m", p.m);
  pos("vehicle.n", p.n);
  pos("vehicle.Rn", p.Rn);
  pos("vehicle.R", p.R);
  pos("vehicle.L", p.L);
  pos("vehicle.V", p.V);
  pos("vehicle.Cx0", p.Cx0);
  pos("vehicle.rho", p.rho);
  pos("cavity.radius_factor", p.radius_factor);
  pos("cavity.rate_factor", p.rate_factor);
  pos("integrator.dt", p.dt);
  if (!(std::isfinite(p.g) && p.g >= 0)) fail("vehicle.g", "must be >= 0");
  if (!(p.sigma > 0 && p.sigma < 1)) fail("vehicle.sigma", "must be in (0, 1) (got " + num(p.sigma) + ")");
  if (p.cavity_model == CavityModel::kFixed) pos("cavity.Rc", p.Rc_fixed);
  for (double v : {p.pi1_min, p.pi1_max, p.pi3_min, p.pi3_max, p.Rc_dot_fixed})
    if (!std::isfinite(v)) fail("polytope", "bounds must be finite");
  if (p.plant == PlantModel::kFrozenLpv) {
    if (!(std::isfinite(p.frozen_pi1) && p.frozen_pi1 >= 0)) fail("model.frozen_pi1", "must be a finite number >= 0");
    if (!(std::isfinite(p.frozen_pi3) && p.frozen_pi3 >= 0)) fail("model.frozen_pi3", "must be a finite number >= 0");
  }
  checkCrossKeys(p, fail);
}

VehicleParams vehicleParamsFromYaml(const YAML::Node& root, const std::string& file) {
  VehicleParams p;
  p.source = file;
  ConfigReader r(root, file);

  auto v = r.child("vehicle");
  p.g = v.nonNegative("g", p.g);
  p.m = v.positive("m", p.m);
  p.n = v.positive("n", p.n);
  p.Rn = v.positive("Rn", p.Rn);
  p.R = v.positive("R", p.R);
  p.L = v.positive("L", p.L);
  p.V = v.positive("V", p.V);
  p.sigma = v.inOpenInterval("sigma", 0.0, 1.0, p.sigma);
  p.Cx0 = v.positive("Cx0", p.Cx0);
  p.rho = v.positive("rho", p.rho);

  auto c = r.child("cavity");
  p.cavity_model = c.choice("model", "logvinovich", {"logvinovich", "fixed"}) == "fixed" ? CavityModel::kFixed
                                                                                         : CavityModel::kLogvinovich;
  p.Rc_fixed = c.positive("Rc", p.Rc_fixed);
  p.Rc_dot_fixed = c.number("Rc_dot", p.Rc_dot_fixed);
  p.radius_factor = c.positive("radius_factor", p.radius_factor);
  p.rate_factor = c.positive("rate_factor", p.rate_factor);

  auto mdl = r.child("model");
  p.variant = mdl.choice("variant", "corrected", {"corrected", "as-printed"}) == "as-printed"
                  ? ModelVariant::kAsPrinted
                  : ModelVariant::kCorrected;
  p.plant = mdl.choice("plant", "nonlinear", {"nonlinear", "frozen-lpv"}) == "frozen-lpv" ? PlantModel::kFrozenLpv
                                                                                          : PlantModel::kNonlinear;
  // The frozen parameters are required by, and only meaningful for, the frozen-LPV plant: a value
  // given for the nonlinear plant would be silently ignored, so it is an error.
  if (p.plant == PlantModel::kFrozenLpv) {
    for (const char* k : {"frozen_pi1", "frozen_pi3"})
      if (!mdl.has(k))  // reported at the `plant:` line that asks for it
        throw scv::common::ConfigError(file, std::string("model.") + k, mdl.lineOf("plant"),
                                       "required with model.plant: frozen-lpv");
    p.frozen_pi1 = mdl.nonNegative("frozen_pi1");
    p.frozen_pi3 = mdl.nonNegative("frozen_pi3");
  } else {
    for (const char* k : {"frozen_pi1", "frozen_pi3"})
      if (mdl.has(k)) mdl.fail(k, "only used with model.plant: frozen-lpv");
  }

  auto poly = r.child("polytope");
  const auto pi1 = poly.numbers("pi1", std::vector<double>{p.pi1_min, p.pi1_max}, 2);
  const auto pi3 = poly.numbers("pi3", std::vector<double>{p.pi3_min, p.pi3_max}, 2);
  p.pi1_min = pi1[0];
  p.pi1_max = pi1[1];
  p.pi3_min = pi3[0];
  p.pi3_max = pi3[1];

  auto integ = r.child("integrator");
  p.dt = integ.positive("dt", p.dt);

  r.rejectUnknown();

  // Cross-key checks, reported against the key (and line) they are about.
  auto fail = [&](const std::string& dotted, const std::string& reason) {
    const auto dot = dotted.find('.');
    ConfigReader section = dotted.substr(0, dot) == "vehicle"    ? v
                           : dotted.substr(0, dot) == "cavity"   ? c
                           : dotted.substr(0, dot) == "polytope" ? poly
                                                                 : integ;
    section.fail(dotted.substr(dot + 1), reason);
  };
  checkCrossKeys(p, fail);
  return p;
}

VehicleParams loadVehicleParams(const std::string& path, const std::vector<std::string>& overrides) {
  YAML::Node root = scv::common::loadYamlFile(path);
  for (const auto& o : overrides) scv::common::applyOverride(root, o);
  return vehicleParamsFromYaml(root, path);
}

}  // namespace scv::model
