#pragma once
// Fault appliers: one small object per concern, owned by the service that applies that concern's
// faults. Each owns a FaultSchedule restricted to its faults, so a service hands every fault
// command to each of its appliers (handle) and publishes what advance() returns as bench events.
// Every applier is deterministic given its seed and the sequence of calls (lockstep recordings stay
// byte-identical): random decisions are drawn with uniform01(seed, hash(fault id), counter).
//
//   service            applier(s)                                     call point
//   sensor-emulator    SensorFaultApplier, CommFaultQueue<Sensor>     after sampling / before publishing
//   plant              PlantFaultApplier,  CommFaultQueue<Truth>      before each integration step
//   mpc                ComputeFaultApplier, CommFaultQueue<Command>   around the controller step
//   actuator-gateway   ActuatorFaultApplier, CommFaultQueue<Actuator> around the actuator model / CAN write
//   supervisor         ProcessFaultApplier                            each supervisor tick
#include <algorithm>
#include <array>
#include <cstdint>
#include <deque>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "scv/faults/fault_schedule.hpp"
#include "scv/faults/random.hpp"

namespace scv::faults {

// Common part: the schedule, live commands and events.
class ScheduledApplier {
 public:
  CommandResult handle(const FaultCommand& cmd, double t_now) { return schedule_.handle(cmd, t_now); }
  std::vector<FaultEvent> advance(double t) { return schedule_.advance(t); }
  const FaultSchedule& schedule() const { return schedule_; }
  FaultSchedule& schedule() { return schedule_; }

 protected:
  ScheduledApplier(const std::vector<FaultSpec>& faults, FaultSchedule::Filter filter, uint64_t seed)
      : schedule_(faults, std::move(filter)), seed_(seed) {}
  double draw(const FaultSpec& f, uint64_t salt, uint64_t counter) const;
  FaultSchedule schedule_;
  uint64_t seed_;
};

// ------------------------------------------------------------------ sensor
// Transforms one sensor reading (values z, w, theta, q and their validity, as the sensor emulator
// produced them). Order within a channel: latency (the value of delay_s ago), noise_scale (needs
// the noise component), bias, drift, spikes, stuck, nan, dropout. Invalid input channels stay
// invalid. Dropout leaves value NaN / valid false (the emulator's convention for a missing
// channel); nan leaves valid true (the case the mpc's validator must catch).
class SensorFaultApplier : public ScheduledApplier {
 public:
  SensorFaultApplier(const std::vector<FaultSpec>& faults, uint64_t seed);

  // Product of the active noise_scale factors of a channel (1 when none). The emulator multiplies
  // its noise standard deviation by it: this is how noise scaling is applied when the noise
  // component is not passed to apply().
  double noiseScale(int channel, double t) const;

  // t: bench time of the reading. noise: the noise the emulator added to each value (if known);
  // when given, noise_scale faults add (factor - 1) * noise. Call once per sample, in order.
  void apply(double t, std::array<double, 4>& value, std::array<bool, 4>& valid,
             const std::array<double, 4>* noise = nullptr);

 private:
  struct Past {
    double t;
    double value;
    bool valid;
    double noise;
  };
  std::array<std::deque<Past>, 4> history_;  // per channel, oldest first, the last 2 s (max latency)
  std::array<double, 4> last_output_{};      // last value published per channel (for stuck-at hold)
  std::array<bool, 4> have_last_{};
  std::map<std::string, double> stuck_latch_;  // fault id -> held value
  uint64_t samples_ = 0;
};

// ------------------------------------------------------------------ communication
// Per-topic delivery queue implementing drop, added latency (bench time), duplicates and
// reordering. The topic's writer pushes each sample with its bench time and publishes what
// popReady returns (in lockstep: every tick, after pushing that tick's sample).
// Decisions for the n-th pushed sample are drawn with counter n, so they depend only on the seed and
// the push sequence. Delivery keeps push order (a delay that ends does not make newer samples
// overtake delayed ones: ready times never decrease); only comm.reorder reorders: a sample picked
// for reordering is held back and released right after the next sample (a pairwise swap: the
// sample behind a held one is never held itself).
// A duplicate is released immediately after its original. A held-back sample whose fault ends is
// released at the next popReady.
template <class T>
class CommFaultQueue : public ScheduledApplier {
 public:
  CommFaultQueue(std::string topic, const std::vector<FaultSpec>& faults, uint64_t seed)
      : ScheduledApplier(faults, commOnTopic(topic), seed ^ hashName(topic)), topic_(std::move(topic)) {
    topicWriter(topic_);  // validates the topic name
  }
  const std::string& topic() const { return topic_; }

  // extra_delay_s: a delay of the writer's own (compute.mpc_delay in lockstep: the command becomes
  // available that much later in bench time); added to comm.delay, and the same order rule holds.
  void push(const T& sample, double t, double extra_delay_s = 0.0) {
    const uint64_t n = pushed_++;
    double delay = 0.0, p_drop = 0.0, p_dup = 0.0, p_reorder = 0.0;
    const FaultSpec *drop = nullptr, *dup = nullptr, *reo = nullptr;
    for (const auto* f : schedule_.activeAt(t)) {
      const auto& k = f->spec.kind;
      if (k == "comm.delay") delay += f->spec.params.at("delay_s");
      if (k == "comm.drop" && f->spec.params.at("probability") > p_drop) {
        p_drop = f->spec.params.at("probability");
        drop = &f->spec;
      }
      if (k == "comm.duplicate" && f->spec.params.at("probability") > p_dup) {
        p_dup = f->spec.params.at("probability");
        dup = &f->spec;
      }
      if (k == "comm.reorder" && f->spec.params.at("probability") > p_reorder) {
        p_reorder = f->spec.params.at("probability");
        reo = &f->spec;
      }
    }
    if (drop && draw(*drop, 1, n) < p_drop) {
      ++dropped_;
      return;
    }
    const double ready = std::max(t + delay + extra_delay_s, last_ready_);
    last_ready_ = ready;
    const bool duplicate = dup && draw(*dup, 2, n) < p_dup;
    const bool reorder = reo && draw(*reo, 3, n) < p_reorder;
    Item item{sample, ready, reorder ? reo->id : std::string()};
    queue_.push_back(item);
    if (duplicate) {
      ++duplicated_;
      queue_.push_back(Item{sample, ready, std::string()});
    }
  }

  // Samples due at bench time t, in delivery order.
  std::vector<T> popReady(double t) {
    std::vector<T> out;
    // Held-back samples whose reorder fault is no longer active: release them first.
    for (auto it = held_.begin(); it != held_.end();) {
      if (schedule_.activeAt(t, "comm.reorder", topic_).empty()) {
        out.push_back(it->sample);
        it = held_.erase(it);
      } else {
        ++it;
      }
    }
    while (!queue_.empty() && queue_.front().ready_s <= t + 1e-9) {  // 1e-9: sums of periods
      Item item = std::move(queue_.front());
      queue_.erase(queue_.begin());
      if (!item.reorder_by.empty() && held_.empty()) {
        ++reordered_;
        item.reorder_by.clear();
        held_.push_back(std::move(item));
        continue;
      }
      out.push_back(std::move(item.sample));
      for (auto& h : held_) out.push_back(std::move(h.sample));
      held_.clear();
    }
    return out;
  }

  std::size_t inFlight() const { return queue_.size() + held_.size(); }
  uint64_t dropped() const { return dropped_; }
  uint64_t duplicated() const { return duplicated_; }
  uint64_t reordered() const { return reordered_; }

 private:
  struct Item {
    T sample;
    double ready_s;
    std::string reorder_by;  // non-empty: to be held back behind the next sample
  };
  std::string topic_;
  std::vector<Item> queue_;  // ready_s non-decreasing
  std::vector<Item> held_;
  double last_ready_ = -1e300;
  uint64_t pushed_ = 0, dropped_ = 0, duplicated_ = 0, reordered_ = 0;
};

// ------------------------------------------------------------------ actuator
// What the actuator faults change on one channel (fin 0, cavitator 1) at time t.
struct ActuatorChannelFault {
  bool stuck = false;
  std::optional<double> stuck_angle_rad;  // stuck with no angle: hold the position at the fault's start
  std::optional<double> travel_max_rad;   // |deflection| <= this (combine with the nominal travel)
  std::optional<double> rate_max_rad_s;   // combine with the nominal rate: the smaller one
};

class ActuatorFaultApplier : public ScheduledApplier {
 public:
  ActuatorFaultApplier(const std::vector<FaultSpec>& faults, uint64_t seed);
  // The faults on channel ch (0 fin, 1 cavitator) at t. applied_now is the channel's current
  // position: a stuck fault without an angle latches it the first time it is seen active, and
  // stuck_angle_rad then holds that latched position.
  ActuatorChannelFault channel(int ch, double t, double applied_now);
  // Call once per CAN frame the gateway sends: true if this frame's transmission must fail
  // (GatewayCanLink's transmit-failure switch). Decisions use a frame counter.
  bool canTransmitFails(double t);
  bool canFaultActive(double t) const;

  // Plain actuator transform for callers without an actuator model: the command clamped to the
  // reduced travel, moved at most the reduced rate * dt from `applied` (the previous position),
  // stuck channels held. Returns the new position. (Nominal limits are the caller's.)
  std::array<double, 2> constrain(double t, double dt, const std::array<double, 2>& commanded,
                                  const std::array<double, 2>& applied);

 private:
  std::map<std::string, double> latch_;  // stuck fault id -> held position
  uint64_t frames_ = 0;
};

// ------------------------------------------------------------------ plant
struct PlantPerturbation {
  double radius_factor = 1.0;       // cavity radius = factor * nominal Rc
  std::optional<double> speed_m_s;  // nullopt: nominal speed
  double force_n = 0.0;             // external normal force, N, positive down
  double moment_nm = 0.0;           // external pitch moment, N m, positive nose-up
};

class PlantFaultApplier : public ScheduledApplier {
 public:
  PlantFaultApplier(const std::vector<FaultSpec>& faults, double nominal_speed_m_s, uint64_t seed = 0);
  // Several radius faults multiply; several speed faults: the latest started wins; forces add.
  PlantPerturbation at(double t) const;
  double nominalSpeed() const { return nominal_speed_; }

 private:
  double nominal_speed_;
};

// ------------------------------------------------------------------ process / compute
enum class ProcessAction { kKill, kRestart, kPause, kResume };
const char* toString(ProcessAction a);
struct ProcessCommand {
  ProcessAction action;
  std::string service;  // "plant", "sensor-emulator", "mpc", "actuator-gateway"
  int signal = 0;       // kKill: 9 or 15; kPause: SIGSTOP; kResume: SIGCONT; kRestart: 0
  std::string fault_id;
  double t_s = 0.0;
};

// For the run supervisor: turns the process faults' events into actions on the services.
// kill -> kKill (and kRestart when the fault is cleared); pause -> kPause / kResume.
class ProcessFaultApplier : public ScheduledApplier {
 public:
  explicit ProcessFaultApplier(const std::vector<FaultSpec>& faults);
  static std::vector<ProcessCommand> actions(const std::vector<FaultEvent>& events);
  // Convenience: advance(t) and the actions for its events (events returned through `events`).
  std::vector<ProcessCommand> step(double t, std::vector<FaultEvent>* events = nullptr);
  bool isDown(const std::string& service, double t) const;  // killed or paused at t
};

// For the mpc: the extra computation delay to add to the control step at t (sum of active faults).
class ComputeFaultApplier : public ScheduledApplier {
 public:
  explicit ComputeFaultApplier(const std::vector<FaultSpec>& faults);
  double extraDelay_s(double t) const;
};

}  // namespace scv::faults
