#pragma once
// The controllers' design model as the bench builds it: config/vehicle.yaml -> LPV -> ZOH at 8 ms.
#include <string>
#include <vector>

#include "scv/control/controller.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/params.hpp"

namespace scv::control::testgen {

inline ControllerContext designContext(const std::vector<std::string>& overrides = {}) {
  const scv::model::VehicleParams p =
      scv::model::loadVehicleParams(std::string(SCV_CONFIG_DIR) + "/vehicle.yaml", overrides);
  ControllerContext ctx;
  ctx.model = scv::model::discretize(scv::model::buildLpvModel(p), 0.008);
  ctx.V = p.V;
  return ctx;
}

}  // namespace scv::control::testgen
