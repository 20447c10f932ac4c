#pragma once
// Where a tick class (plant_tick.hpp, sensor_tick.hpp, mpc_tick.hpp, gateway_tick.hpp) sends what
// its detectors find: a service publishes it on the bench-event topic (ServiceFaults), the
// in-process loop keeps it. The tick classes never block on it.
#include <string>

#include "scv/faults/detectors.hpp"

namespace scv::hil {

class TickReport {
 public:
  virtual void detection(const scv::faults::Detection& d, long tick) = 0;
  // Any other bench event (e.g. the gateway's "failsafe_recovered").
  virtual void event(int severity, const std::string& kind, const std::string& text, double t, long tick) = 0;

 protected:
  ~TickReport() = default;
};

}  // namespace scv::hil
