#pragma once
// The bench's wiring in one place: which service publishes and reads which data topic, what the
// supervisor waits to be matched before the clock starts, and the names in the run directory
// (docs/architecture.md, "Run directory"). The topics' own CSV files are TopicTraits<T>::kCsvFile.
#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

#include "scv/hil/bench_settings.hpp"

namespace scv::supervisor {

// Data topics by their fault-target names (TopicMark.topic, TickInput, the faults' targets).
namespace topic {
inline constexpr const char* kTruth = "truth";
inline constexpr const char* kSensor = "sensor";
inline constexpr const char* kCommand = "command";
inline constexpr const char* kActuator = "actuator";
}  // namespace topic
inline constexpr std::array<const char*, 4> kDataTopics = {topic::kTruth, topic::kSensor, topic::kCommand,
                                                           topic::kActuator};

struct ServiceWiring {
  const char* service;
  const char* publishes;      // its one data topic
  const char* reads;          // the data topic it steps on
  bool every_control_period;  // real time: its period is control_period_s, else the bench tick
};
// In scv::hil::kServiceNames order (data-flow order), which the services also use.
inline constexpr std::array<ServiceWiring, 4> kWiring = {{
    {"plant", topic::kTruth, topic::kActuator, false},
    {"sensor-emulator", topic::kSensor, topic::kTruth, false},
    {"mpc", topic::kCommand, topic::kSensor, true},
    {"actuator-gateway", topic::kActuator, topic::kCommand, false},
}};
static_assert(
    [] {
      for (size_t i = 0; i < kWiring.size(); ++i)
        if (std::string_view(kWiring[i].service) != scv::hil::kServiceNames[i]) return false;
      return true;
    }(),
    "kWiring must list the services of scv::hil::kServiceNames, in that order");

inline const ServiceWiring& wiringOf(std::string_view service) {
  for (const auto& w : kWiring)
    if (service == w.service) return w;
  throw std::out_of_range("no bench service '" + std::string(service) + "'");
}

// Readers of the clock and of fault commands: the four services and the recorder.
inline constexpr int kServiceAndRecorderReaders = static_cast<int>(kWiring.size()) + 1;

// The run directory (besides one <topic>.csv per topic, header row with units):
//   scenario.resolved.yaml   the fully resolved scenario the services were started with
//   timing.csv               wall-clock part of the control commands (solve time): kept out of
//                            control_command.csv so that lockstep recordings are byte-identical
//   hop_latency.csv          lockstep: per tick, sensor->command and command->actuator latency
//                            seen at the recorder, us (wall clock)
//   rt_<service>.csv         real time: per period, wake-up latency and interval, us (wall clock;
//                            written by each service, scv::dds::periodLogFile)
//   summary.json             metrics, deadline misses, outcome, resolved configuration
//   logs/<service>.log       each service's stdout/stderr
namespace run_file {
inline constexpr const char* kResolvedScenario = "scenario.resolved.yaml";
inline constexpr const char* kTiming = "timing.csv";
inline constexpr const char* kHopLatency = "hop_latency.csv";
inline constexpr const char* kSummary = "summary.json";
inline constexpr const char* kLogs = "logs";
inline std::string serviceLog(const std::string& service) { return std::string(kLogs) + "/" + service + ".log"; }
// The log of the n-th restart (counted over the run) of a service killed by a process fault.
inline std::string restartLog(const std::string& service, int n) {
  return std::string(kLogs) + "/" + service + ".restart" + std::to_string(n) + ".log";
}
}  // namespace run_file

}  // namespace scv::supervisor
