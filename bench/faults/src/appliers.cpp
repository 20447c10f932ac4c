#include "scv/faults/appliers.hpp"

#include <cmath>
#include <csignal>
#include <limits>

#include "scv/faults/random.hpp"

namespace scv::faults {
namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kMaxLatency_s = 2.0;  // the range limit of sensor.latency's delay_s
constexpr double kTimeEps = 1e-9;      // bench-time comparisons of sums of floating periods
}  // namespace

double ScheduledApplier::draw(const FaultSpec& f, uint64_t salt, uint64_t counter) const {
  return uniform01(seed_, hashName(f.id) ^ splitmix64(salt), counter);
}

// ------------------------------------------------------------------ sensor
SensorFaultApplier::SensorFaultApplier(const std::vector<FaultSpec>& faults, uint64_t seed)
    : ScheduledApplier(faults, ofClass(FaultClass::kSensor), seed) {}

double SensorFaultApplier::noiseScale(int channel, double t) const {
  double k = 1.0;
  for (const auto* f : schedule_.activeAt(t, "sensor.noise_scale", sensorChannels().at(channel)))
    k *= f->spec.params.at("factor");
  return k;
}

void SensorFaultApplier::apply(double t, std::array<double, 4>& value, std::array<bool, 4>& valid,
                               const std::array<double, 4>* noise) {
  const uint64_t n = samples_++;
  const auto active = schedule_.activeAt(t);
  for (int c = 0; c < 4; ++c) {
    auto& h = history_[c];
    h.push_back({t, value[c], valid[c], noise ? (*noise)[c] : 0.0});
    while (h.size() > 1 && h[1].t <= t - kMaxLatency_s - kTimeEps) h.pop_front();

    const std::string& name = sensorChannels()[c];
    std::vector<const FaultSpec*> mine;
    for (const auto* f : active)
      if (f->spec.target == name) mine.push_back(&f->spec);
    double v = value[c], nz = noise ? (*noise)[c] : 0.0;
    bool ok = valid[c];
    auto each = [&](const char* kind, auto&& fn) {
      for (const auto* f : mine)
        if (f->kind == kind) fn(*f);
    };
    // latency: the reading of delay_s ago (the newest one at or before t - delay).
    double delay = 0.0;
    each("sensor.latency", [&](const FaultSpec& f) { delay += f.params.at("delay_s"); });
    if (delay > 0.0) {
      const Past* found = nullptr;
      for (auto it = h.rbegin(); it != h.rend(); ++it)
        if (it->t <= t - delay + kTimeEps) {
          found = &*it;
          break;
        }
      if (found) {
        v = found->value;
        ok = found->valid;
        nz = found->noise;
      } else {  // nothing that old yet (start of the run): no reading
        v = kNaN;
        ok = false;
      }
    }
    if (ok) {
      if (noise) each("sensor.noise_scale", [&](const FaultSpec& f) { v += (f.params.at("factor") - 1.0) * nz; });
      each("sensor.bias", [&](const FaultSpec& f) { v += f.params.at("offset"); });
      each("sensor.drift", [&](const FaultSpec& f) { v += f.params.at("rate") * (t - f.start_s); });
      each("sensor.spikes", [&](const FaultSpec& f) {
        if (draw(f, 1, n) < f.params.at("probability"))
          v += (draw(f, 2, n) < 0.5 ? -1.0 : 1.0) * f.params.at("amplitude");
      });
    }
    each("sensor.stuck", [&](const FaultSpec& f) {
      if (auto fixed = param(f, "value")) {
        v = *fixed;
      } else {
        auto [it, inserted] = stuck_latch_.emplace(f.id, have_last_[c] ? last_output_[c] : v);
        v = it->second;
      }
      ok = std::isfinite(v);
    });
    if (ok)
      each("sensor.nan", [&](const FaultSpec& f) {
        if (draw(f, 3, n) < f.params.at("probability")) v = kNaN;
      });
    each("sensor.dropout", [&](const FaultSpec& f) {
      if (draw(f, 4, n) < f.params.at("probability")) {
        v = kNaN;
        ok = false;
      }
    });
    if (!ok) v = kNaN;
    value[c] = v;
    valid[c] = ok;
    if (ok && std::isfinite(v)) {
      last_output_[c] = v;
      have_last_[c] = true;
    }
  }
}

// ------------------------------------------------------------------ actuator
ActuatorFaultApplier::ActuatorFaultApplier(const std::vector<FaultSpec>& faults, uint64_t seed)
    : ScheduledApplier(faults, ofClass(FaultClass::kActuator), seed) {}

ActuatorChannelFault ActuatorFaultApplier::channel(int ch, double t, double applied_now) {
  ActuatorChannelFault r;
  const std::string& name = actuatorChannels().at(ch);
  for (const auto* f : schedule_.activeAt(t)) {
    if (f->spec.target != name) continue;
    const auto& k = f->spec.kind;
    if (k == "actuator.stuck") {
      r.stuck = true;
      if (auto a = param(f->spec, "angle_rad")) {
        r.stuck_angle_rad = *a;
      } else {
        r.stuck_angle_rad = latch_.emplace(f->spec.id, applied_now).first->second;
      }
    } else if (k == "actuator.travel") {
      const double m = f->spec.params.at("max_rad");
      r.travel_max_rad = r.travel_max_rad ? std::min(*r.travel_max_rad, m) : m;
    } else if (k == "actuator.rate_limit") {
      const double m = f->spec.params.at("rate_rad_s");
      r.rate_max_rad_s = r.rate_max_rad_s ? std::min(*r.rate_max_rad_s, m) : m;
    }
  }
  return r;
}

bool ActuatorFaultApplier::canFaultActive(double t) const {
  for (const auto* f : schedule_.activeAt(t))
    if (f->spec.kind == "actuator.can_tx_failure") return true;
  return false;
}

bool ActuatorFaultApplier::canTransmitFails(double t) {
  const uint64_t n = frames_++;
  bool fails = false;
  for (const auto* f : schedule_.activeAt(t))
    if (f->spec.kind == "actuator.can_tx_failure" && draw(f->spec, 5, n) < f->spec.params.at("probability"))
      fails = true;
  return fails;
}

std::array<double, 2> ActuatorFaultApplier::constrain(double t, double dt, const std::array<double, 2>& commanded,
                                                      const std::array<double, 2>& applied) {
  std::array<double, 2> out{};
  for (int ch = 0; ch < 2; ++ch) {
    const ActuatorChannelFault f = channel(ch, t, applied[ch]);
    if (f.stuck) {
      out[ch] = *f.stuck_angle_rad;
      continue;
    }
    double c = std::isfinite(commanded[ch]) ? commanded[ch] : applied[ch];
    if (f.travel_max_rad) c = std::clamp(c, -*f.travel_max_rad, *f.travel_max_rad);
    if (f.rate_max_rad_s) {
      const double step = *f.rate_max_rad_s * dt;
      c = applied[ch] + std::clamp(c - applied[ch], -step, step);
    }
    out[ch] = c;
  }
  return out;
}

// ------------------------------------------------------------------ plant
PlantFaultApplier::PlantFaultApplier(const std::vector<FaultSpec>& faults, double nominal_speed_m_s, uint64_t seed)
    : ScheduledApplier(faults, ofClass(FaultClass::kPlant), seed), nominal_speed_(nominal_speed_m_s) {}

PlantPerturbation PlantFaultApplier::at(double t) const {
  PlantPerturbation p;
  auto ramp = [t](const FaultSpec& f) {
    const double r = f.params.count("ramp_s") ? f.params.at("ramp_s") : 0.0;
    return r > 0.0 ? std::clamp((t - f.start_s) / r, 0.0, 1.0) : 1.0;
  };
  for (const auto* sf : schedule_.activeAt(t)) {
    const auto& f = sf->spec;
    if (f.kind == "plant.radius_step") {
      p.radius_factor *= f.params.at("factor");
    } else if (f.kind == "plant.radius_ramp") {
      p.radius_factor *= 1.0 + (f.params.at("factor") - 1.0) * ramp(f);
    } else if (f.kind == "plant.speed") {
      p.speed_m_s = nominal_speed_ + (f.params.at("speed_m_s") - nominal_speed_) * ramp(f);
    } else if (f.kind == "plant.force_pulse") {
      p.force_n += f.params.at("force_n");
      p.moment_nm += f.params.at("moment_nm");
    }
  }
  return p;
}

// ------------------------------------------------------------------ process / compute
const char* toString(ProcessAction a) {
  switch (a) {
    case ProcessAction::kKill:
      return "kill";
    case ProcessAction::kRestart:
      return "restart";
    case ProcessAction::kPause:
      return "pause";
    case ProcessAction::kResume:
      return "resume";
  }
  return "?";
}

ProcessFaultApplier::ProcessFaultApplier(const std::vector<FaultSpec>& faults)
    : ScheduledApplier(faults, ofClass(FaultClass::kProcess), 0) {}

std::vector<ProcessCommand> ProcessFaultApplier::actions(const std::vector<FaultEvent>& events) {
  std::vector<ProcessCommand> a;
  for (const auto& e : events) {
    const bool injected = e.type == FaultEvent::Type::kInjected;
    if (e.spec.kind == "process.kill") {
      if (injected) {
        a.push_back(
            {ProcessAction::kKill, e.spec.target, static_cast<int>(e.spec.params.at("signal")), e.spec.id, e.t_s});
      } else {
        a.push_back({ProcessAction::kRestart, e.spec.target, 0, e.spec.id, e.t_s});
      }
    } else if (e.spec.kind == "process.pause") {
      a.push_back({injected ? ProcessAction::kPause : ProcessAction::kResume, e.spec.target,
                   injected ? SIGSTOP : SIGCONT, e.spec.id, e.t_s});
    }
  }
  return a;
}

std::vector<ProcessCommand> ProcessFaultApplier::step(double t, std::vector<FaultEvent>* events) {
  auto ev = advance(t);
  auto a = actions(ev);
  if (events) *events = std::move(ev);
  return a;
}

bool ProcessFaultApplier::isDown(const std::string& service, double t) const {
  for (const auto* f : schedule_.activeAt(t))
    if (f->spec.target == service) return true;
  return false;
}

ComputeFaultApplier::ComputeFaultApplier(const std::vector<FaultSpec>& faults)
    : ScheduledApplier(faults, ofClass(FaultClass::kCompute), 0) {}

double ComputeFaultApplier::extraDelay_s(double t) const {
  double d = 0.0;
  for (const auto* f : schedule_.activeAt(t, "compute.mpc_delay", "mpc")) d += f->spec.params.at("delay_s");
  return d;
}

}  // namespace scv::faults
