#pragma once
// Glue between the appliers and the plain bench objects of scv_hil and scv_model (header-only:
// include it where those libraries are linked, i.e. in the services; scv_faults itself does not
// depend on them). Each function replaces one call the service already makes:
//
//   sensor-emulator:  reading = sampleWithFaults(faults, emulator, nominal_sensors, t, truth);
//                                                      // instead of emulator.sample(t, truth)
//   actuator-gateway: out = stepWithFaults(faults, model, nominal_actuators, t, dt, commanded);
//                                                      // instead of model.step(dt, commanded)
//   plant:            applyPlantFaults(faults, plant, t, &applied);  // before plant.step(u)
#include <cmath>

#include "scv/faults/appliers.hpp"
#include "scv/hil/actuator_model.hpp"
#include "scv/hil/sensor_emulator.hpp"
#include "scv/model/plant.hpp"

namespace scv::faults {

// Noise scaling goes through the emulator's noise_std (so the emulator's own random stream is
// untouched: it draws the same numbers whatever the std); every other sensor fault transforms the
// reading afterwards.
inline scv::hil::SensorReading sampleWithFaults(SensorFaultApplier& faults, scv::hil::SensorEmulator& emulator,
                                                const scv::hil::SensorConfig& nominal, double t,
                                                const scv::hil::Vec4& truth) {
  for (int c = 0; c < 4; ++c) {
    scv::hil::SensorChannelConfig cfg = nominal.channel[c];
    cfg.noise_std *= faults.noiseScale(c, t);
    if (cfg.noise_std != emulator.config().channel[c].noise_std) emulator.setChannelConfig(c, cfg);
  }
  scv::hil::SensorReading r = emulator.sample(t, truth);
  faults.apply(t, r.value, r.valid);
  return r;
}

// The actuator model's limits for this step: nominal ones tightened by the active faults. A stuck
// channel keeps its position (the model's stuck flag); stuck at an angle moves it there first.
inline scv::hil::ActuatorOutput stepWithFaults(ActuatorFaultApplier& faults, scv::hil::ActuatorModel& model,
                                               const scv::hil::ActuatorConfig& nominal, double t, double dt,
                                               const scv::hil::Vec2& commanded) {
  scv::hil::Vec2 position = model.applied();
  bool moved = false;
  for (int c = 0; c < 2; ++c) {
    const ActuatorChannelFault f = faults.channel(c, t, position[c]);
    scv::hil::ActuatorChannelConfig cfg = nominal.channel[c];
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
inline void applyPlantFaults(const PlantFaultApplier& faults, scv::model::VehiclePlant& plant, double t,
                             PlantPerturbation* applied) {
  const PlantPerturbation p = faults.at(t);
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

}  // namespace scv::faults
