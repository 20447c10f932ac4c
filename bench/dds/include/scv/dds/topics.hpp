#pragma once
// The bench's topics: one place that ties each IDL type to its topic name, its QoS profiles (in
// config/qos/scv_bench_qos.xml) and the CSV file it is recorded to.
#include <string>
#include <string_view>

#include "scv_bench.h"
#include "scv_benchPubSubTypes.h"

namespace scv::dds {

// QoS profile names; their contents live only in the XML file.
namespace profiles {
inline constexpr const char* kParticipant = "scv_participant";
inline constexpr const char* kReliableWriter = "scv_reliable_writer";
inline constexpr const char* kReliableReader = "scv_reliable_reader";
inline constexpr const char* kHeartbeatWriter = "scv_heartbeat_writer";
inline constexpr const char* kHeartbeatReader = "scv_heartbeat_reader";
inline constexpr const char* kLatchedWriter = "scv_latched_writer";
inline constexpr const char* kLatchedReader = "scv_latched_reader";
}  // namespace profiles

template <class T>
struct TopicTraits;

#define SCV_DDS_TOPIC(Type, topic_name, csv_name, writer_profile, reader_profile) \
  template <>                                                                     \
  struct TopicTraits<Type> {                                                      \
    using PubSubType = Type##PubSubType;                                          \
    static constexpr const char* kName = topic_name;                              \
    static constexpr const char* kCsvFile = csv_name;                             \
    static constexpr const char* kWriterProfile = writer_profile;                 \
    static constexpr const char* kReaderProfile = reader_profile;                 \
  }

SCV_DDS_TOPIC(PlantTruth, "scv_plant_truth", "plant_truth.csv", profiles::kReliableWriter, profiles::kReliableReader);
SCV_DDS_TOPIC(SensorSample, "scv_sensor_sample", "sensor_sample.csv", profiles::kReliableWriter,
              profiles::kReliableReader);
SCV_DDS_TOPIC(ControlCommand, "scv_control_command", "control_command.csv", profiles::kReliableWriter,
              profiles::kReliableReader);
SCV_DDS_TOPIC(ActuatorState, "scv_actuator_state", "actuator_state.csv", profiles::kReliableWriter,
              profiles::kReliableReader);
SCV_DDS_TOPIC(BenchClock, "scv_bench_clock", "bench_clock.csv", profiles::kReliableWriter, profiles::kReliableReader);
// Lockstep watermarks of the four data topics: reliable KEEP_ALL like the data they count. One DDS
// topic per data topic (topicMarkName), so that a mark reaches only that topic's reader and the
// recorder.
SCV_DDS_TOPIC(TopicMark, "scv_topic_mark", "topic_mark.csv", profiles::kReliableWriter, profiles::kReliableReader);
SCV_DDS_TOPIC(TickAck, "scv_tick_ack", "tick_ack.csv", profiles::kReliableWriter, profiles::kReliableReader);
SCV_DDS_TOPIC(ServiceStatus, "scv_service_status", "service_status.csv", profiles::kHeartbeatWriter,
              profiles::kHeartbeatReader);
SCV_DDS_TOPIC(BenchEvent, "scv_bench_event", "bench_event.csv", profiles::kLatchedWriter, profiles::kLatchedReader);
SCV_DDS_TOPIC(FaultCommand, "scv_fault_command", "fault_command.csv", profiles::kLatchedWriter,
              profiles::kLatchedReader);

#undef SCV_DDS_TOPIC

// The DDS topic of the marks of data topic `topic` (fault-target name: truth, sensor, command,
// actuator), e.g. scv_topic_mark_command.
inline std::string topicMarkName(const std::string& topic) {
  return std::string(TopicTraits<TopicMark>::kName) + "_" + topic;
}

// One bench event (BenchEvent), kind and text cut to the IDL bounds (string<32>, string<256>):
// services and the supervisor publish them alike.
inline BenchEvent makeBenchEvent(int severity, const std::string& kind, const std::string& text, double t, long tick) {
  BenchEvent e;
  e.header().t_s(t);
  e.header().tick(tick);
  e.severity(severity);
  e.kind(kind.substr(0, 31));
  e.text(text.substr(0, 255));
  return e;
}

// BenchClock.phase
enum class ClockPhase : int { kRun = 0, kStop = 1 };
// ServiceStatus.state
enum class ServiceState : int { kStarting = 0, kReady = 1, kRunning = 2, kStopping = 3, kFailed = 4 };
// PlantTruth.contact
enum class Contact : int { kNone = 0, kBottom = 1, kTop = -1 };  // = scv::model::Contact
// FaultCommand.action
enum class FaultAction : int { kInject = 0, kClear = 1 };

}  // namespace scv::dds
