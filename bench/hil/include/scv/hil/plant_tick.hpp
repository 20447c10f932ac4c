#pragma once
// The plant's part of a bench tick, shared by the plant service and InProcessLoop: the truth of
// t_k, then [t_k, t_k + T] integrated with the actuator state held, the plant faults active at t_k
// applied first (cavity radius, speed, external load: docs/faults.md).
#include <vector>

#include "scv/faults/appliers.hpp"
#include "scv/faults/fault_spec.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/hil/types.hpp"
#include "scv/model/plant.hpp"

namespace scv::hil {

class PlantTick {
 public:
  // Throws std::invalid_argument when the bench tick is not a whole number of integrator steps.
  PlantTick(const Scenario& s, const std::vector<scv::faults::FaultSpec>& faults);

  const Vec4& state() const { return plant_.state(); }
  // The planing state (contact, force, h', pi) of state().
  const scv::model::PlaningState& planing() const { return plant_.lastPlaning(); }
  // [t, t + T] with u held; the faults' schedule must have been advanced to t.
  void integrate(double t, const Vec2& u);

  scv::faults::PlantFaultApplier& faults() { return faults_; }

 private:
  scv::model::VehiclePlant plant_;
  int substeps_;  // integrator steps per bench tick
  scv::faults::PlantFaultApplier faults_;
  scv::faults::PlantPerturbation applied_;
};

}  // namespace scv::hil
