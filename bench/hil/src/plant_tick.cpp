#include "scv/hil/plant_tick.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "scv/hil/fault_adapters.hpp"

namespace scv::hil {

PlantTick::PlantTick(const Scenario& s, const std::vector<scv::faults::FaultSpec>& faults)
    : plant_(s.vehicle_params, s.initial_state), faults_(faults, s.vehicle_params.V, s.seed) {
  const double T = s.tickPeriod();
  const double n = T / plant_.dt();
  substeps_ = static_cast<int>(std::lround(n));
  if (substeps_ < 1 || std::abs(n - substeps_) > 1e-9)
    throw std::invalid_argument("the bench tick (" + std::to_string(T) +
                                " s) is not a multiple of the integrator step (" + std::to_string(plant_.dt()) + " s)");
}

void PlantTick::integrate(double t, const Vec2& u) {
  applyPlantFaults(faults_, plant_, t, &applied_);
  for (int i = 0; i < substeps_; ++i) plant_.step(u);
}

}  // namespace scv::hil
