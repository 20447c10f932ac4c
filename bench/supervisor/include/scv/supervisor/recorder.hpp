#pragma once
// The recorder: reads every topic of the bench, writes each to <run dir>/<topic>.csv (the
// control commands' wall-clock part to timing.csv), and keeps what the supervisor needs while and
// after the run: heartbeats and liveliness, lockstep tick marks and acks, live fault commands,
// and the truths, commands and events the summary is computed from.
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "scv/dds/csv.hpp"
#include "scv/dds/lockstep.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/periodic_timer.hpp"

namespace scv::supervisor {

// Wakes the supervisor whenever the recorder receives a sample.
class Notifier {
 public:
  void notify();
  void waitFor(std::chrono::milliseconds d);

 private:
  std::mutex m_;
  std::condition_variable cv_;
  uint64_t gen_ = 0;
};

// What the summary is computed from, taken out of the recorder at the end of the run.
struct Recording {
  std::vector<scv::dds::PlantTruth> truths;
  std::vector<scv::dds::ControlCommand> commands;
  std::vector<scv::dds::BenchEvent> events;
  std::map<std::string, scv::dds::ServiceStatus> final_status;  // each service's last heartbeat
  std::vector<std::pair<std::string, uint64_t>> rows;           // rows written per file
  std::vector<scv::dds::ActuatorState> actuators;               // applied deflections, saturation flags
};

class Recorder {
 public:
  using Clock = std::chrono::steady_clock;
  // lockstep: the writers' tick marks are read too (and counted by dataMatched()).
  Recorder(scv::dds::Participant& p, const std::filesystem::path& dir, Notifier& notify, bool lockstep);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  // The summary's inputs, copied out under the lock.
  Recording recording();
  // Live fault commands received since the last call (the supervisor applies the process faults).
  std::vector<scv::dds::FaultCommand> takeFaultCommands();

  // Lockstep restart: the killed process's last status is dropped, so that readyAgain() waits for
  // the new process (Ready, no tick done yet).
  void forgetStatus(const std::string& service);
  bool readyAgain(const std::string& service);
  // Services whose heartbeat has not been alive for longer than `grace`. A killed service is
  // normally reported first by waitpid; this catches a hung one (and a short lapse of a loaded
  // machine that misses the 200 ms lease once is forgiven).
  std::vector<std::string> lostFor(Clock::duration grace);
  bool allReady(std::vector<std::string>& not_ready);
  // Every data topic has its one writer matched, acks and heartbeats all four services.
  bool dataMatched() const;

  // Lockstep: the recorder holds every sample of tick k on each data topic (its mark arrived and
  // the samples it counts). A protocol error (marks going backwards) is returned in *error.
  bool tickRecorded(int64_t k, std::string* error);
  // Lockstep: the published count of the newest mark on a data topic (what a stopped writer has
  // published, for the marks the supervisor sends on its behalf).
  uint64_t markedCount(const std::string& topic);
  scv::dds::Reader<scv::dds::TickAck>& acks();

  // Lockstep hop latencies seen at the recorder (CLOCK_MONOTONIC arrival times of the samples of
  // one tick): sensor(k) -> command(k) includes the controller's step, command(k) -> actuator(k)
  // the gateway's. Wall clock, so written apart (hop_latency.csv).
  void writeHopLatency(const std::filesystem::path& path);

  // Writes what every file has buffered (a timer thread also does so for the lines older than the
  // flush interval, so that a file written rarely, bench_event.csv, is on disk as soon as the
  // frequent ones).
  void flush();
  // The first write error of any recording ("<path>: <reason>"), "" if none; the file ends on its
  // last whole line and records nothing more.
  std::string writeError() const;
  // A service that reported itself failed (ServiceStatus state failed, e.g. it cannot write its
  // own recording): "<service>: <its message>", "" if none.
  std::string failedService() const;

 private:
  template <class T>
  struct Channel {
    std::unique_ptr<scv::dds::CsvFile> file;
    std::unique_ptr<scv::dds::Reader<T>> reader;
  };
  template <class T>
  std::unique_ptr<Channel<T>> record(std::function<void(const T&)> keep, bool queue = false,
                                     typename scv::dds::Reader<T>::LivelinessCallback on_liveliness = {},
                                     const std::string& topic_name = scv::dds::TopicTraits<T>::kName,
                                     scv::dds::CsvFile* shared_file = nullptr);
  std::vector<std::pair<std::string, uint64_t>> rowCounts() const;
  void arrival(std::vector<int64_t>& v, int64_t tick);
  scv::dds::TopicTickGate& gate(const std::string& topic) { return gates_.at(topic); }  // under m_
  template <class Header>
  void onDataSample(const std::string& topic, const Header& h);
  void onMark(const std::string& topic, int64_t tick, uint64_t published);
  void flushLoop();

  scv::dds::Participant& p_;
  std::filesystem::path dir_;
  Notifier& notify_;
  bool lockstep_;
  mutable std::mutex m_;
  std::map<std::string, scv::dds::TopicTickGate> gates_;  // per data topic (lockstep)
  std::string mark_error_;
  std::vector<scv::dds::CsvFile*> files_;
  std::unique_ptr<scv::dds::CsvFile> timing_;
  std::vector<scv::dds::PlantTruth> truths_;
  std::vector<scv::dds::ControlCommand> commands_;
  std::vector<scv::dds::ActuatorState> actuators_;
  std::vector<scv::dds::BenchEvent> events_;
  std::vector<scv::dds::FaultCommand> fault_commands_;
  std::map<std::string, scv::dds::ServiceStatus> last_status_;
  std::map<scv::dds::Reader<scv::dds::ServiceStatus>::Handle, std::string> writer_service_;
  std::map<std::string, Clock::time_point> lost_since_;
  std::string failed_service_;  // the first ServiceStatus in state failed
  std::string write_error_;     // the first write error (hop_latency.csv, written apart)
  std::vector<int64_t> rx_sensor_, rx_command_, rx_actuator_;
  std::unique_ptr<Channel<scv::dds::PlantTruth>> truth_;
  std::unique_ptr<Channel<scv::dds::SensorSample>> sensor_;
  std::unique_ptr<Channel<scv::dds::ControlCommand>> command_;
  std::unique_ptr<Channel<scv::dds::ActuatorState>> actuator_;
  std::unique_ptr<scv::dds::CsvFile> mark_file_;
  std::vector<std::unique_ptr<Channel<scv::dds::TopicMark>>> marks_;
  std::unique_ptr<Channel<scv::dds::BenchClock>> clock_;
  std::unique_ptr<Channel<scv::dds::BenchEvent>> event_;
  std::unique_ptr<Channel<scv::dds::FaultCommand>> fault_;
  std::unique_ptr<Channel<scv::dds::TickAck>> ack_;
  std::unique_ptr<Channel<scv::dds::ServiceStatus>> status_;
  std::mutex flush_m_;
  std::condition_variable flush_cv_;
  bool flush_quit_ = false;
  std::thread flusher_;  // started last, joined first (~Recorder)
};

}  // namespace scv::supervisor
