#pragma once
// What every bench service shares: its command line, SIGTERM/SIGINT handling, a DDS participant,
// the clock it follows, the tick acks it answers with, and a heartbeat (ServiceStatus) thread.
//
// Command line of every service (written by `scvbench run`, documented in docs/architecture.md):
//   scv-<service> --scenario RUN_DIR/scenario.resolved.yaml --domain N --mode lockstep|realtime
//                 --run-dir RUN_DIR [--qos FILE] [--interface ADDR ...] [--peer ADDR ...]
//                 [--discovery-server ID@ADDR:PORT ...] [--remote-clock] [--security-dir DIR]
#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "scv/dds/csv.hpp"
#include "scv/dds/lockstep.hpp"
#include "scv/dds/participant.hpp"

namespace scv::dds {

enum class Mode { kLockstep, kRealtime };
Mode parseMode(const std::string& s);  // throws std::invalid_argument
const char* toString(Mode m);

struct ServiceArgs {
  std::string scenario;  // resolved scenario file
  int domain = -1;
  Mode mode = Mode::kLockstep;
  std::string run_dir = ".";
  std::string qos = defaultQosFile();
  // --interface ADDR, --peer ADDR, --discovery-server ID@ADDR:PORT (each repeatable): the
  // participant's network (NetworkConfig); none: the QoS profile's loopback transport.
  NetworkConfig network;
  // --security-dir DIR: DDS Security with this keystore, as the identity of the service's name
  // (docs/security.md); none: no security.
  std::string security_dir;
  // --remote-clock: this service runs on another host than the supervisor; the start sample's
  // epoch is translated into this host's clock (BenchClock::sent_monotonic_ns).
  bool remote_clock = false;
  // --epoch NS (real time, a service restarted by a process fault): the run's common epoch
  // (CLOCK_MONOTONIC ns), so it joins the running bench without the start sample it missed.
  int64_t epoch_ns = 0;
  // --resume TICK:INPUT:OUTPUT (lockstep, a service restarted by a process fault): it joins the
  // running bench at tick TICK; its input topic had INPUT samples through TICK - 1 (its tick gate
  // starts counting there) and its output topic OUTPUT (its marks continue that count, which the
  // supervisor kept while it was down). resume_tick < 0: a normal start at tick 0.
  int64_t resume_tick = -1;
  uint64_t resume_input_count = 0;
  uint64_t resume_output_count = 0;
};
// Throws std::invalid_argument naming the bad or missing option.
ServiceArgs parseServiceArgs(int argc, char** argv);

// SIGTERM/SIGINT set a flag (installed once per process); services poll it in Run().
void installShutdownHandlers();
bool shutdownRequested();
void requestShutdown();

// Real time: the run directory's file of a service's per-period timing (ServiceNode::logPeriod).
inline std::string periodLogFile(const std::string& service) { return "rt_" + service + ".csv"; }

// Wait granularity of blocking reads in service loops: how fast a service notices SIGTERM.
inline constexpr std::chrono::milliseconds kPollSlice{50};

class ServiceNode {
 public:
  // follows_clock: the service paces itself on BenchClock samples (the plant in lockstep, every
  // service's start in real time); the others only watch the clock for the stop phase.
  // periods: the scenario's publishing periods, for the data topics' DEADLINE (input_deadline.hpp);
  // default: the XML profiles' period.
  ServiceNode(const std::string& name, const ServiceArgs& args, bool follows_clock, const DataPeriods& periods = {});
  ~ServiceNode();

  Participant& participant() { return *participant_; }
  const std::string& name() const { return name_; }
  const ServiceArgs& args() const { return args_; }

  // Lockstep: waits for the next clock sample (run or stop). nullopt on shutdown request.
  std::optional<BenchClock> waitClock();
  // Real time: waits for the supervisor's start sample (phase run, epoch set); nullopt on shutdown.
  std::optional<BenchClock> waitStart();
  // True once the supervisor sent phase stop (non-blocking; real-time loops poll it).
  bool stopReceived();
  // Real time: a service done with its periods stays up until the supervisor's stop (or a
  // signal): ending earlier would look like a crash.
  void waitStop();
  void ackTick(int64_t tick, double t);

  // Waits for `reader` to deliver a sample whose header tick is `tick`, polling the shutdown flag.
  // Samples of older ticks are a protocol violation (lost/reordered). nullopt on shutdown or stop.
  template <class T>
  std::optional<T> waitForTick(Reader<T>& reader, int64_t tick);

  // Heartbeat contents.
  void setState(ServiceState s, const std::string& message = "");
  void setProgress(uint64_t ticks_done, uint64_t deadline_misses, double last_period_s, double t);
  // Publishes one status sample now (also done by the heartbeat thread every 100 ms).
  void publishStatus();
  // Real time: one row of RUN_DIR/rt_<service>.csv per period (wall-clock timing, for the jitter
  // figures of `scvbench perf`). If the file cannot be written the service reports itself failed
  // (ServiceStatus state failed, the message naming the file and the error) and records no more.
  void logPeriod(int64_t period, int64_t wake_latency_ns, int64_t interval_ns, bool missed);

 private:
  void heartbeatLoop();
  std::string name_;
  ServiceArgs args_;
  std::unique_ptr<Participant> participant_;
  std::unique_ptr<Reader<BenchClock>> clock_;
  std::unique_ptr<Writer<TickAck>> ack_;
  std::unique_ptr<Writer<ServiceStatus>> status_;
  std::unique_ptr<CsvFile> period_log_;
  bool period_log_failed_ = false;
  std::mutex status_m_;
  ServiceStatus status_sample_;
  bool follows_clock_;
  std::atomic<bool> stop_seen_{false};
  std::atomic<bool> hb_quit_{false};
  std::thread hb_;
};

template <class T>
std::optional<T> ServiceNode::waitForTick(Reader<T>& reader, int64_t tick) {
  while (!shutdownRequested() && !stop_seen_) {
    auto s = reader.waitNext(kPollSlice);
    if (!s) continue;
    if (s->header().tick() == tick) return s;
    throw ProtocolError(name_ + ": expected tick " + std::to_string(tick) + " on " + TopicTraits<T>::kName +
                        ", got tick " + std::to_string(s->header().tick()));
  }
  return std::nullopt;
}

}  // namespace scv::dds
