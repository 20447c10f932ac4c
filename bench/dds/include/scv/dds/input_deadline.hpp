#pragma once
// DDS DEADLINE on the services' data inputs (docs/faults.md, "Detection and fail-safe").
//
// The four data topics (truth, sensor, command, actuator) are written with the profile
// scv_data_writer, which offers the DEADLINE period that real-time readers request with
// scv_deadline_reader (a reader's requested period must not be shorter than the writer's offered
// one, or they do not match; both live in config/qos/scv_bench_qos.xml). A real-time service's
// participant turns the deadline on for every data input it reads (Participant::
// requestInputDeadlines, set by ServiceNode in --mode realtime), so that no input can be
// forgotten; lockstep readers keep scv_reliable_reader, because virtual time pauses between ticks.
// The reader's listener counts the misses into an InputDeadlineStatus of its participant; the
// service polls them once per period (scv::faults::DeadlineMonitor) and reports them as bench
// events: listener threads publish nothing themselves.
#include <atomic>
#include <cstdint>
#include <string>

#include "scv/dds/topics.hpp"

namespace scv::dds {

namespace profiles {
inline constexpr const char* kDataWriter = "scv_data_writer";
inline constexpr const char* kDeadlineReader = "scv_deadline_reader";
}  // namespace profiles

// Which topics are service data inputs, and their fault-target name (the subject of a
// deadline_missed detection, as the ledger relates it to comm/process faults).
template <class T>
struct DeadlineInput {
  static constexpr bool kWatched = false;
};
#define SCV_DEADLINE_INPUT(Type, fault_topic, writer)    \
  template <>                                          \
  struct DeadlineInput<Type> {                         \
    static constexpr bool kWatched = true;             \
    static constexpr const char* kTopic = fault_topic; \
    static constexpr const char* kWriter = writer;     \
  }
SCV_DEADLINE_INPUT(PlantTruth, "truth", "plant");
SCV_DEADLINE_INPUT(SensorSample, "sensor", "sensor-emulator");
SCV_DEADLINE_INPUT(ControlCommand, "command", "mpc");
SCV_DEADLINE_INPUT(ActuatorState, "actuator", "actuator-gateway");
#undef SCV_DEADLINE_INPUT

// Counted by one reader's listener thread, read by the service thread.
// The same reader also requests the writers' LIVELINESS (AUTOMATIC, lease in the profiles): a
// killed or stopped writer process stops asserting it and is reported after the lease.
struct InputDeadlineStatus {
  InputDeadlineStatus(std::string t, std::string w) : topic(std::move(t)), writer(std::move(w)) {}
  const std::string topic;                // truth, sensor, command, actuator
  const std::string writer;               // the service that writes it
  std::atomic<uint64_t> missed{0};        // total requested deadlines missed (DDS total_count)
  std::atomic<uint64_t> received{0};      // samples received
  std::atomic<uint64_t> writers_lost{0};  // sum of positive not_alive_count changes
  std::atomic<uint64_t> writers_alive{0}; // sum of positive alive_count changes
};

}  // namespace scv::dds
