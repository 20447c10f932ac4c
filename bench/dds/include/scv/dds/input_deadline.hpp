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

// The DEADLINE period of a data topic is kDeadlinePeriods of its publishing period: one late or
// lost period (jitter up to 1.5 periods on a loaded machine) is tolerated, two missing ones are
// reported, like the gateway's 2-period command watchdog. The XML profiles hold it for the 8 ms
// tick of the shipped scenarios (20 ms); a service given its scenario's periods (DataPeriods)
// offers and requests the scenario's own, so a scenario with another tick or control period gets
// the same rule instead of false deadline_missed reports (24 ms periods: every period missed).
inline constexpr double kDeadlinePeriods = 2.5;

// Publishing periods of the data topics in real time: truth, sensor and actuator every bench
// tick, command every control period. Zero: not known (the XML profiles' period applies).
struct DataPeriods {
  double tick_s = 0.0;
  double control_s = 0.0;
  // The DEADLINE period of `topic` (truth, sensor, command, actuator), s; 0 if not known.
  double deadlineS(const std::string& topic) const {
    return kDeadlinePeriods * (topic == "command" ? control_s : tick_s);
  }
};

// Which topics are service data inputs, and their fault-target name (the subject of a
// deadline_missed detection, as the ledger relates it to comm/process faults).
template <class T>
struct DeadlineInput {
  static constexpr bool kWatched = false;
};
#define SCV_DEADLINE_INPUT(Type, fault_topic, writer)  \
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
// The same reader also requests the writers' LIVELINESS (MANUAL_BY_TOPIC, lease in the profiles;
// see Participant::assertDataWriterLiveliness): a killed or stopped writer process stops asserting
// it and is reported after the lease.
struct InputDeadlineStatus {
  InputDeadlineStatus(std::string t, std::string w) : topic(std::move(t)), writer(std::move(w)) {}
  const std::string topic;                 // truth, sensor, command, actuator
  const std::string writer;                // the service that writes it
  std::atomic<uint64_t> missed{0};         // total requested deadlines missed (DDS total_count)
  std::atomic<uint64_t> received{0};       // samples received
  std::atomic<uint64_t> writers_lost{0};   // sum of positive not_alive_count changes
  std::atomic<uint64_t> writers_alive{0};  // sum of positive alive_count changes
};

}  // namespace scv::dds
