#pragma once
// The fault appliers of scv_faults applied to the plain bench objects (sensor emulator, actuator
// model, plant). Here, not in scv_faults, so that the fault library does not depend on the HIL one;
// the tick classes (sensor_tick.hpp, gateway_tick.hpp, plant_tick.hpp) are their only callers:
//
//   reading = sampleWithFaults(faults, emulator, nominal_sensors, t, truth);  // emulator.sample(t, truth)
//   out = stepWithFaults(faults, model, nominal_actuators, t, dt, commanded);  // model.step(dt, commanded)
//   applyPlantFaults(faults, plant, t, &applied);                              // before plant.step(u)
#include <cmath>

#include "scv/faults/appliers.hpp"
#include "scv/hil/actuator_model.hpp"
#include "scv/hil/sensor_emulator.hpp"
#include "scv/hil/types.hpp"
#include "scv/model/plant.hpp"

namespace scv::hil {

// Noise scaling goes through the emulator's noise_std (so the emulator's own random stream is
// untouched: it draws the same numbers whatever the std); every other sensor fault transforms the
// reading afterwards.
inline SensorReading sampleWithFaults(scv::faults::SensorFaultApplier& faults, SensorEmulator& emulator,
                                      const SensorConfig& nominal, double t, const Vec4& truth) {
  for (int c = 0; c < 4; ++c) {
    SensorChannelConfig cfg = nominal.channel[c];
    cfg.noise_std *= faults.noiseScale(c, t);
    if (cfg.noise_std != emulator.config().channel[c].noise_std) emulator.setChannelConfig(c, cfg);
  }
  SensorReading r = emulator.sample(t, truth);
  faults.apply(t, r.value, r.valid);
  return r;
}

// The actuator model's limits for this step: nominal ones tightened by the active faults. A stuck
// channel keeps its position (the model's stuck flag); stuck at an angle moves it there first.
inline ActuatorOutput stepWithFaults(scv::faults::ActuatorFaultApplier& faults, ActuatorModel& model,
                                     const ActuatorConfig& nominal, double t, double dt, const Vec2& commanded) {
  Vec2 position = model.applied();
  bool moved = false;
  for (int c = 0; c < 2; ++c) {
    const scv::faults::ActuatorChannelFault f = faults.channel(c, t, position[c]);
    ActuatorChannelConfig cfg = nominal.channel[c];
    if (f.travel_max_rad) {
      const double m = *f.travel_max_rad;
      cfg.travel_min_rad = cfg.travel_limit ? std::max(cfg.travel_min_rad, -m) : -m;
      cfg.travel_max_rad = cfg.travel_limit ? std::min(cfg.travel_max_rad, m) : m;
      if (cfg.travel_min_rad > cfg.travel_max_rad) cfg.travel_min_rad = cfg.travel_max_rad;
      cfg.travel_limit = true;
    }
    if (f.rate_max_rad_s) {
      cfg.rate_max_rad_s = cfg.rate_limit ? std::min(cfg.rate_max_rad_s, *f.rate_max_rad_s) : *f.rate_max_rad_s;
      cfg.rate_limit = true;
    }
    cfg.stuck = cfg.stuck || f.stuck;
    if (f.stuck && position[c] != *f.stuck_angle_rad) {
      position[c] = *f.stuck_angle_rad;
      moved = true;
    }
    model.setChannelConfig(c, cfg);
  }
  if (moved) model.reset(position);
  return model.step(dt, commanded);
}

// Sets the plant's speed, cavity radius factor and external load when they change (setSpeed and
// setRadiusFactor rebuild the cavity, so they are not called every step). `applied` is the
// caller's record of what is in effect (start with a default PlantPerturbation).
inline void applyPlantFaults(const scv::faults::PlantFaultApplier& faults, scv::model::VehiclePlant& plant, double t,
                             scv::faults::PlantPerturbation* applied) {
  const scv::faults::PlantPerturbation p = faults.at(t);
  if (p.radius_factor != applied->radius_factor) plant.setRadiusFactor(p.radius_factor);
  if (p.speed_m_s != applied->speed_m_s) plant.setSpeed(p.speed_m_s ? *p.speed_m_s : faults.nominalSpeed());
  if (p.force_n != applied->force_n || p.moment_nm != applied->moment_nm) {
    scv::model::ExternalLoad load;
    load.force_N = p.force_n;
    load.moment_Nm = p.moment_nm;
    plant.setExternalLoad(load);
  }
  *applied = p;
}

}  // namespace scv::hil
