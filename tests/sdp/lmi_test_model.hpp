#pragma once
// The controllers' design model as the bench builds it: config/vehicle.yaml -> LPV -> ZOH at 8 ms.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "scv/control/controller.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"
#include "scv/model/plant.hpp"
#include "scv/sdp/ipm_solver.hpp"

namespace scv::control::testgen {

inline ControllerContext designContext(const std::vector<std::string>& overrides = {}) {
  const scv::model::VehicleParams p =
      scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml", overrides);
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008);
  ctx.V = p.V;
  ctx.params = p;
  return ctx;
}

// The solver settings the LMI tests compare with: gap and primal feasibility 1e-8 (tighter than the
// controller's 1e-7, so that "the same optimum" is checked below the controller's own accuracy), the
// dual residual relaxed to 1e-5 (ipm_solver.hpp: it stalls near 1e-6 on these problems).
inline scv::sdp::SolverOptions tightOptions() {
  scv::sdp::SolverOptions o;
  o.gap_tolerance = 1e-8;
  o.feasibility_tolerance = 1e-8;
  o.dual_feasibility_tolerance = 1e-5;
  o.max_iterations = 100;
  return o;
}

// A result whose x the controller would apply (its LMIs hold; near_optimal: cost to ~1e-5).
inline bool usable(const scv::sdp::SolverResult& r) {
  return r.status == scv::sdp::SolverStatus::kOptimal || r.status == scv::sdp::SolverStatus::kNearOptimal;
}

// 1 + the largest block norm of F_0: the scale of an eigenvalue feasibility tolerance.
inline double dataScale(const scv::sdp::SdpProblem& p) {
  double s = 0.0;
  for (const auto& b : p.matrix(0)) s = std::max(s, b.norm());
  return 1.0 + s;
}

// The deployed LMI controller settings (N = 3) without the wall-clock budget: a closed loop in a
// test must not depend on the load of the test machine (lockstep runs do the same).
inline LmiControllerConfig unbudgetedConfig() {
  LmiControllerConfig cfg;
  cfg.horizon = 3;
  cfg.time_budget_ms = 0.0;
  return cfg;
}

// The 1 m depth step in process, for tests that run a controller over it step by step:
// scv_model's nonlinear VehiclePlant (config/vehicle.yaml) from rest, reference z = 1 m from t = 0,
// the command held over each 8 ms period (bench time t = 8 ms k).
struct StepLoop {
  scv::model::VehiclePlant plant{scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml")};
  int substeps = static_cast<int>(std::lround(0.008 / plant.dt()));  // plant steps per control period

  ControlInput input(int k) const {
    ControlInput in;
    in.step = k;
    in.t = k * 0.008;
    in.x = plant.state();
    in.x_ref << 1.0, 0.0, 0.0, 0.0;
    return in;
  }
  void advance(const Eigen::Vector2d& u) {
    for (int s = 0; s < substeps; ++s) plant.step(u);
  }
};

}  // namespace scv::control::testgen
