#include "scv/supervisor/run_bench.hpp"

#include <sched.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <ctime>
#include <set>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <map>
#include <mutex>
#include <ostream>
#include <sstream>
#include <thread>

#include "scv/common/config.hpp"
#include "scv/common/json.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/dds/csv.hpp"
#include "scv/dds/domain_lease.hpp"
#include "scv/supervisor/live_bench.hpp"
#include "scv/dds/lockstep.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/dds/process_group.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/faults/appliers.hpp"
#include "scv/faults/fault_schedule.hpp"
#include "scv/faults/ledger.hpp"
#include "scv/hil/metrics.hpp"
#include "scv/hil/reference.hpp"
#include "scv/hil/scenario.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace scv::supervisor {
using namespace scv::dds;
using scv::hil::BenchSettings;
using scv::hil::kServiceNames;
using scv::hil::readBenchSettings;
namespace {

// SCHED_FIFO at `priority` for the calling thread (the supervisor's main thread: everything it
// starts afterwards inherits it) for the object's lifetime; `why` is set when the kernel refuses.
class RealtimeScheduling {
 public:
  RealtimeScheduling(int priority, std::string& why) {
    old_policy_ = ::sched_getscheduler(0);
    ::sched_getparam(0, &old_param_);
    sched_param p{};
    p.sched_priority = priority;
    if (::sched_setscheduler(0, SCHED_FIFO, &p) != 0) {
      why = std::string("cannot switch to SCHED_FIFO: ") + std::strerror(errno) +
            " (needs root, CAP_SYS_NICE or an rtprio limit; set bench.realtime_priority: 0 to run without)";
      return;
    }
    active_ = true;
  }
  ~RealtimeScheduling() {
    if (active_) ::sched_setscheduler(0, old_policy_, &old_param_);
  }
  RealtimeScheduling(const RealtimeScheduling&) = delete;
  RealtimeScheduling& operator=(const RealtimeScheduling&) = delete;

 private:
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
  bool active_ = false;
};

// Wakes the supervisor loop whenever a sample it waits for arrives.
class Notifier {
 public:
  void notify() {
    {
      std::lock_guard lk(m_);
      ++gen_;
    }
    cv_.notify_all();
  }
  void waitFor(std::chrono::milliseconds d) {
    std::unique_lock lk(m_);
    uint64_t g = gen_;
    cv_.wait_for(lk, d, [&] { return gen_ != g; });
  }

 private:
  std::mutex m_;
  std::condition_variable cv_;
  uint64_t gen_ = 0;
};

// Records every topic to <dir>/<topic>.csv and keeps what the summary needs in memory.
class Recorder {
 public:
  Recorder(Participant& p, const fs::path& dir, Notifier& notify, bool lockstep)
      : p_(p), dir_(dir), notify_(notify), lockstep_(lockstep) {
    for (const char* topic : {"truth", "sensor", "command", "actuator"}) gates_.emplace(topic, TopicTickGate(topic));
    timing_ = std::make_unique<CsvFile>((dir / "timing.csv").string(), timingCsvHeader());
    truth_ = record<PlantTruth>([this](const PlantTruth& s) {
      std::lock_guard lk(m_);
      truths_.push_back(s);
      onDataSample("truth", s.header());
    });
    sensor_ = record<SensorSample>([this](const SensorSample& s) {
      arrival(rx_sensor_, s.header().tick());
      std::lock_guard lk(m_);
      onDataSample("sensor", s.header());
    });
    command_ = record<ControlCommand>([this](const ControlCommand& c) {
      if (c.computed()) {
        std::string row;
        timingCsvRow(row, c);
        timing_->writeLine(row);
      }
      arrival(rx_command_, c.header().tick());
      std::lock_guard lk(m_);
      commands_.push_back(c);
      onDataSample("command", c.header());
    });
    actuator_ = record<ActuatorState>([this](const ActuatorState& a) {
      arrival(rx_actuator_, a.header().tick());
      std::lock_guard lk(m_);
      onDataSample("actuator", a.header());
    });
    // Lockstep: the writers' marks tell how many samples of each data topic a tick brought (one
    // DDS topic per data topic, all recorded to topic_mark.csv).
    mark_file_ = std::make_unique<CsvFile>((dir / TopicTraits<TopicMark>::kCsvFile).string(), csvHeader<TopicMark>());
    files_.push_back(mark_file_.get());
    auto on_mark = [this](const TopicMark& m) {
      std::lock_guard lk(m_);
      onMark(m.topic().to_string(), m.header().tick(), m.published());
    };
    for (const char* topic : {"truth", "sensor", "command", "actuator"})
      marks_.push_back(record<TopicMark>(on_mark, false, {}, topicMarkName(topic), mark_file_.get()));
    clock_ = record<BenchClock>({});
    // Fault and detection events are kept for the fault ledger (summary.json "faults").
    event_ = record<BenchEvent>([this](const BenchEvent& e) {
      std::lock_guard lk(m_);
      events_.push_back(e);
    });
    fault_ = record<FaultCommand>([this](const FaultCommand& c) {
      std::lock_guard lk(m_);
      fault_commands_.push_back(c);
    });
    // Acks are recorded and also queued: the lockstep loop consumes them.
    ack_ = record<TickAck>({}, /*queue=*/true);
    status_ = record<ServiceStatus>(
        [this](const ServiceStatus& s) {
          std::lock_guard lk(m_);
          last_status_[s.service().to_string()] = s;
          // a heartbeat is proof of life (also of a restarted service, whose new writer is not
          // the one whose liveliness was lost)
          lost_since_.erase(s.service().to_string());
        },
        false, [this](int alive_change, int not_alive_change, const Reader<ServiceStatus>::Handle& h) {
          std::lock_guard lk(m_);
          auto it = writer_service_.find(h);
          const std::string service = it != writer_service_.end() ? it->second : std::string("unknown service");
          if (not_alive_change > 0) lost_since_.emplace(service, Clock::now());
          if (alive_change > 0) lost_since_.erase(service);
        });
  }

  // The summary's inputs, copied out under the lock.
  std::vector<PlantTruth> truths() {
    std::lock_guard lk(m_);
    return truths_;
  }
  std::vector<ControlCommand> commands() {
    std::lock_guard lk(m_);
    return commands_;
  }
  // Live fault commands received since the last call (the supervisor applies the process faults).
  std::vector<FaultCommand> takeFaultCommands() {
    std::lock_guard lk(m_);
    std::vector<FaultCommand> r;
    r.swap(fault_commands_);
    return r;
  }
  std::vector<BenchEvent> events() {
    std::lock_guard lk(m_);
    return events_;
  }
  std::map<std::string, ServiceStatus> lastStatus() {
    std::lock_guard lk(m_);
    return last_status_;
  }
  // Lockstep restart: the killed process's last status is dropped, so that readyAgain() waits for
  // the new process (Ready, no tick done yet).
  void forgetStatus(const std::string& service) {
    std::lock_guard lk(m_);
    last_status_.erase(service);
  }
  bool readyAgain(const std::string& service) {
    std::lock_guard lk(m_);
    auto it = last_status_.find(service);
    return it != last_status_.end() && it->second.state() >= static_cast<int>(ServiceState::kReady) &&
           it->second.ticks_done() == 0;
  }
  // Services whose heartbeat has not been alive for longer than `grace`. A killed service is
  // normally reported first by waitpid; this catches a hung one (and a short lapse of a loaded
  // machine that misses the 200 ms lease once is forgiven).
  std::vector<std::string> lostFor(Clock::duration grace) {
    std::lock_guard lk(m_);
    std::vector<std::string> l;
    for (const auto& [service, since] : lost_since_)
      if (Clock::now() - since > grace) l.push_back(service);
    return l;
  }
  bool allReady(std::vector<std::string>& not_ready) {
    std::lock_guard lk(m_);
    not_ready.clear();
    for (const char* s : kServiceNames) {
      auto it = last_status_.find(s);
      if (it == last_status_.end() || it->second.state() < static_cast<int>(ServiceState::kReady))
        not_ready.push_back(s);
    }
    return not_ready.empty();
  }

  // Lockstep: the recorder holds every sample of tick k on each data topic (its mark arrived and
  // the samples it counts). A protocol error (marks going backwards) is returned in *error.
  bool tickRecorded(int64_t k, std::string* error) {
    std::lock_guard lk(m_);
    if (!mark_error_.empty()) {
      *error = mark_error_;
      return false;
    }
    for (const auto& [topic, g] : gates_)
      if (!g.complete(k)) return false;
    return true;
  }
  // Lockstep: the published count of the newest mark on a data topic (what a stopped writer has
  // published, for the marks the supervisor sends on its behalf).
  uint64_t markedCount(const std::string& topic) {
    std::lock_guard lk(m_);
    return gate(topic).lastMarkedCount();
  }
  Reader<TickAck>& acks() { return *ack_->reader; }
  // Every data topic has its one writer matched.
  bool dataMatched() const {
    return truth_->reader->matchedWriters() >= 1 && sensor_->reader->matchedWriters() >= 1 &&
           command_->reader->matchedWriters() >= 1 && actuator_->reader->matchedWriters() >= 1 &&
           ack_->reader->matchedWriters() >= 4 && status_->reader->matchedWriters() >= 4 &&
           (!lockstep_ || std::all_of(marks_.begin(), marks_.end(),
                                      [](const auto& m) { return m->reader->matchedWriters() >= 1; }));
  }

  // Lockstep hop latencies seen at the recorder (CLOCK_MONOTONIC arrival times of the samples of
  // one tick): sensor(k) -> command(k) includes the controller's step, command(k) -> actuator(k)
  // the gateway's. Wall clock, so written apart (hop_latency.csv).
  void writeHopLatency(const fs::path& path) {
    std::lock_guard lk(m_);
    CsvFile f(path.string(), "tick,sensor_to_command_us,command_to_actuator_us");
    const size_t n = std::min({rx_sensor_.size(), rx_command_.size(), rx_actuator_.size()});
    for (size_t k = 0; k < n; ++k) {
      if (!rx_sensor_[k] || !rx_command_[k] || !rx_actuator_[k]) continue;
      std::string row;
      appendNumber(row, static_cast<long long>(k));
      row += ',';
      appendNumber(row, (rx_command_[k] - rx_sensor_[k]) * 1e-3);
      row += ',';
      appendNumber(row, (rx_actuator_[k] - rx_command_[k]) * 1e-3);
      f.writeLine(row);
    }
  }

  void flush() {
    for (auto* f : files_) f->flush();
    timing_->flush();
  }
  std::vector<std::pair<std::string, uint64_t>> rowCounts() const {
    std::vector<std::pair<std::string, uint64_t>> r;
    for (auto* f : files_) r.emplace_back(fs::path(f->path()).filename().string(), f->lines());
    r.emplace_back("timing.csv", timing_->lines());
    return r;
  }

 private:
  void arrival(std::vector<int64_t>& v, int64_t tick) {
    const int64_t now = monotonicNowNs();
    std::lock_guard lk(m_);
    if (tick < 0 || tick > 10'000'000) return;
    if (v.size() <= static_cast<size_t>(tick)) v.resize(tick + 1, 0);
    v[tick] = now;
  }
  TopicTickGate& gate(const std::string& topic) { return gates_.at(topic); }  // under m_
  // A data sample of `topic` arrived: it counts towards its tick, and the tick's last sample carries
  // the writer's mark (mark_tick >= 0); under m_.
  template <class Header>
  void onDataSample(const std::string& topic, const Header& h) {
    gate(topic).onSample();
    if (h.mark_tick() >= 0) onMark(topic, h.mark_tick(), h.mark_published());
  }
  // A writer's mark of tick (on its last sample of the tick, or a TopicMark); under m_.
  void onMark(const std::string& topic, int64_t tick, uint64_t published) {
    if (!gates_.count(topic)) {
      if (mark_error_.empty()) mark_error_ = "mark of unknown topic '" + topic + "'";
      return;
    }
    try {
      gate(topic).onMark(tick, published);
    } catch (const ProtocolError& e) {
      if (mark_error_.empty()) mark_error_ = e.what();
    }
  }
  template <class T>
  struct Channel {
    std::unique_ptr<CsvFile> file;
    std::unique_ptr<Reader<T>> reader;
  };
  template <class T>
  std::unique_ptr<Channel<T>> record(std::function<void(const T&)> keep, bool queue = false,
                                     typename Reader<T>::LivelinessCallback on_liveliness = {},
                                     const std::string& topic_name = TopicTraits<T>::kName,
                                     CsvFile* shared_file = nullptr) {
    auto c = std::make_unique<Channel<T>>();
    CsvFile* file = shared_file;
    if (!file) {
      c->file = std::make_unique<CsvFile>((dir_ / TopicTraits<T>::kCsvFile).string(), csvHeader<T>());
      file = c->file.get();
      files_.push_back(file);
    }
    c->reader = p_.makeReader<T>(topic_name);
    c->reader->start(
        [this, file, keep](const T& s, const typename Reader<T>::Handle& h) {
          std::string row;
          csvRow(row, s);
          file->writeLine(row);
          {
            std::lock_guard lk(m_);
            writer_service_[h] = s.header().source().to_string();
          }
          if (keep) keep(s);
          notify_.notify();
        },
        std::move(on_liveliness), queue);
    return c;
  }

  Participant& p_;
  fs::path dir_;
  Notifier& notify_;
  bool lockstep_;
  std::mutex m_;
  std::map<std::string, TopicTickGate> gates_;  // per data topic (lockstep)
  std::string mark_error_;
  std::vector<CsvFile*> files_;
  std::unique_ptr<CsvFile> timing_;
  std::vector<PlantTruth> truths_;
  std::vector<ControlCommand> commands_;
  std::vector<BenchEvent> events_;
  std::vector<FaultCommand> fault_commands_;
  std::map<std::string, ServiceStatus> last_status_;
  std::map<Reader<ServiceStatus>::Handle, std::string> writer_service_;
  std::map<std::string, Clock::time_point> lost_since_;
  std::vector<int64_t> rx_sensor_, rx_command_, rx_actuator_;
  std::unique_ptr<Channel<PlantTruth>> truth_;
  std::unique_ptr<Channel<SensorSample>> sensor_;
  std::unique_ptr<Channel<ControlCommand>> command_;
  std::unique_ptr<Channel<ActuatorState>> actuator_;
  std::unique_ptr<CsvFile> mark_file_;
  std::vector<std::unique_ptr<Channel<TopicMark>>> marks_;
  std::unique_ptr<Channel<BenchClock>> clock_;
  std::unique_ptr<Channel<BenchEvent>> event_;
  std::unique_ptr<Channel<FaultCommand>> fault_;
  std::unique_ptr<Channel<TickAck>> ack_;
  std::unique_ptr<Channel<ServiceStatus>> status_;
};

std::string utcStamp() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

void writeResolvedScenario(const fs::path& path, const scv::hil::Scenario& s) {
  // `file` and `vehicle_file` record where the scenario came from; they are not scenario keys, so
  // they go in a comment (the resolved `vehicle:` section holds every vehicle parameter anyway).
  YAML::Node copy = YAML::Clone(s.resolved);
  copy.remove("file");
  copy.remove("vehicle_file");
  YAML::Emitter e;
  e << copy;
  std::ofstream f(path);
  f << "# Fully resolved scenario written by scvbench run from " << s.file
    << " (vehicle base " << (s.vehicle_file.empty() ? "built-in defaults" : s.vehicle_file)
    << "); the services are started with it.\n"
    << e.c_str() << "\n";
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

// Pairs each computed command with the plant truth it was computed for and feeds the metrics
// exactly as scv::hil::InProcessLoop does (truth(k), reference(t_k), command(k)).
scv::hil::RunSummary computeSummary(const scv::hil::Scenario& s, Mode mode, std::vector<PlantTruth> truths,
                                    std::vector<ControlCommand> cmds) {
  std::sort(truths.begin(), truths.end(),
            [](const PlantTruth& a, const PlantTruth& b) { return a.header().seq() < b.header().seq(); });
  std::sort(cmds.begin(), cmds.end(),
            [](const ControlCommand& a, const ControlCommand& b) { return a.header().seq() < b.header().seq(); });
  // a communication fault may have duplicated samples (same seq) or dropped some: each once
  auto sameSeq = [](const auto& a, const auto& b) { return a.header().seq() == b.header().seq(); };
  truths.erase(std::unique(truths.begin(), truths.end(), sameSeq), truths.end());
  cmds.erase(std::unique(cmds.begin(), cmds.end(), sameSeq), cmds.end());
  std::map<int64_t, const PlantTruth*> truth_of_tick;
  for (const auto& t : truths) truth_of_tick.emplace(t.header().tick(), &t);
  scv::hil::RunMetrics metrics(s.reference);
  scv::hil::ReferenceGenerator ref(s.reference);
  size_t ti = 0;
  for (const auto& c : cmds) {
    if (!c.computed()) continue;
    const PlantTruth* tr = nullptr;
    if (mode == Mode::kLockstep) {
      if (auto it = truth_of_tick.find(c.header().tick()); it != truth_of_tick.end()) tr = it->second;
    } else {  // the newest truth published at or before the command's bench time
      while (ti + 1 < truths.size() && truths[ti + 1].header().t_s() <= c.header().t_s()) ++ti;
      if (ti < truths.size() && truths[ti].header().t_s() <= c.header().t_s()) tr = &truths[ti];
    }
    if (!tr) continue;
    scv::hil::MetricsSample m;
    m.t = c.header().t_s();
    m.truth = scv::hil::Vec4(tr->z_m(), tr->w_mps(), tr->theta_rad(), tr->q_radps());
    m.reference = ref.at(m.t);
    m.planing_force_N = tr->planing_force_N();
    m.contact = tr->contact() != static_cast<int>(Contact::kNone);
    m.status = static_cast<scv::control::ControllerStatus>(c.status());
    m.solve_time_ms = c.solve_time_ms();
    m.deadline_miss = c.deadline_missed();
    metrics.add(m);
  }
  return metrics.summary();
}

// summary.json "faults": every fault and detection bench event into one FaultLedger. Events from
// different services arrive in any order; they are replayed in bench-time order, and at equal
// times injections before detections before removals (a fault detected at the tick it was injected
// or cleared is attributed to it).
scv::common::Json faultLedgerJson(std::vector<BenchEvent> events) {
  auto rank = [](const BenchEvent& e) {
    const std::string k = e.kind().to_string();
    return k == "fault_injected" ? 0 : k == "fault_detected" ? 1 : 2;
  };
  std::stable_sort(events.begin(), events.end(), [&](const BenchEvent& a, const BenchEvent& b) {
    if (a.header().t_s() != b.header().t_s()) return a.header().t_s() < b.header().t_s();
    return rank(a) < rank(b);
  });
  scv::faults::FaultLedger ledger;
  for (const auto& e : events) {
    try {
      ledger.onBenchEvent(e.kind().to_string(), e.text().to_string(), e.header().t_s());
    } catch (const std::exception&) {
      // a malformed fault event text (not written by scv_faults) is left out of the ledger
    }
  }
  return ledger.toJson();
}

struct Outcome {
  int code = 0;
  std::string error;
  void fail(int c, const std::string& e) {
    if (code == 0) {
      code = c;
      error = e;
    }
  }
};

}  // namespace

std::string serviceBinDir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

RunResult runBench(const RunOptions& opt, std::ostream& log) {
  RunResult result;
  const auto wall0 = Clock::now();

  // ---- input: scenario (+ --set, --mode) and the bench section -> exit 2 on any error
  scv::hil::Scenario scenario;
  BenchSettings bench;
  Mode mode = Mode::kLockstep;
  std::vector<scv::faults::FaultSpec> fault_specs;
  try {
    std::vector<std::string> sets = opt.sets;
    if (opt.mode) sets.push_back("mode=" + *opt.mode);
    scenario = scv::hil::loadScenario(opt.scenario, sets);
    bench = readBenchSettings(scenario);
    // Validated before anything starts: an unknown kind, target or parameter is bad input (exit 2)
    // naming file, key and line and listing the valid names.
    fault_specs = scv::faults::parseFaults(scenario.faults, scenario.file);
    // Lockstep takes process.kill of the sensor-emulator, mpc or gateway, for the rest of the run or
    // (duration_s) with a restart: the supervisor drops it from the tick barrier and marks its
    // topic on its behalf, and a restarted process joins at a tick (--resume); what it cannot do
    // yet is rejected up front, naming the rule.
    if (parseMode(scenario.mode) == Mode::kLockstep)
      for (size_t i = 0; i < fault_specs.size(); ++i) {
        const auto& f = fault_specs[i];
        if (scv::faults::classOf(f) != scv::faults::FaultClass::kProcess) continue;
        const std::string key = "faults[" + std::to_string(i) + "]";
        if (f.kind != "process.kill")
          throw scv::common::ConfigError(scenario.file, key + ".kind", 0,
                                         f.kind + " needs mode: realtime (lockstep: a resumed service would have to "
                                         "skip the ticks it missed, not supported; use process.kill, or "
                                         "mode: realtime)");
        if (f.target == "plant")
          throw scv::common::ConfigError(scenario.file, key + ".target", 0,
                                         "process.kill of the plant needs mode: realtime (in lockstep the plant "
                                         "paces the bench clock: every tick starts with its truth)");
      }
    mode = parseMode(scenario.mode);
  } catch (const scv::common::ConfigError& e) {
    log << "scvbench run: " << e.what() << "\n";
    result.exit_code = 2;
    result.error = e.what();
    return result;
  } catch (const std::invalid_argument& e) {
    log << "scvbench run: " << opt.scenario << ": " << e.what() << "\n";
    result.exit_code = 2;
    result.error = e.what();
    return result;
  }

  // bench.realtime_priority (real time): SCHED_FIFO for this process before it creates a thread
  // or a service, so that all of them inherit it (fork and exec keep the policy); restored when
  // the run returns. A machine that does not allow it fails the run here, before anything starts.
  std::optional<RealtimeScheduling> rt_sched;
  if (mode == Mode::kRealtime && bench.realtime_priority > 0) {
    std::string why;
    rt_sched.emplace(bench.realtime_priority, why);
    if (!why.empty()) {
      log << "scvbench run: bench.realtime_priority " << bench.realtime_priority << ": " << why << "\n";
      result.exit_code = 1;
      result.error = why;
      return result;
    }
  }

  std::optional<DomainLease> lease;
  try {
    lease.emplace(DomainLease::acquire(opt.domain ? opt.domain : bench.domain));
  } catch (const std::invalid_argument& e) {
    log << "scvbench run: " << e.what() << "\n";
    result.exit_code = 2;
    result.error = e.what();
    return result;
  } catch (const std::exception& e) {
    log << "scvbench run: " << e.what() << "\n";
    result.exit_code = 1;
    result.error = e.what();
    return result;
  }
  const int domain = lease->id();

  fs::path dir = opt.out_dir.empty() ? fs::path("runs") / (scenario.name + "-" + utcStamp()) : fs::path(opt.out_dir);
  std::error_code ec;
  fs::create_directories(dir / "logs", ec);
  if (ec) {
    log << "scvbench run: cannot create " << dir << ": " << ec.message() << "\n";
    result.exit_code = 2;
    result.error = "cannot create output directory";
    return result;
  }
  result.out_dir = dir.string();
  const fs::path resolved_path = dir / "scenario.resolved.yaml";
  writeResolvedScenario(resolved_path, scenario);
  const std::string qos = opt.qos.empty() ? defaultQosFile() : opt.qos;

  installShutdownHandlers();  // Ctrl-C / SIGTERM: stop the services, keep what was recorded
  std::signal(SIGPIPE, SIG_IGN);

  const double dt = scenario.tickPeriod();
  const int64_t n_ticks = scenario.ticks();
  Outcome outcome;
  Notifier notify;
  long ticks_done = 0;
  std::map<std::string, ServiceStatus> final_status;
  std::vector<PlantTruth> truths;
  std::vector<ControlCommand> commands;
  std::vector<BenchEvent> bench_events;
  std::vector<std::pair<std::string, uint64_t>> rows;
  {
    Participant participant(domain, "supervisor", qos);
    Recorder rec(participant, dir, notify, mode == Mode::kLockstep);
    auto clock = participant.makeWriter<BenchClock>();
    auto events = participant.makeWriter<BenchEvent>();
    auto event = [&](int severity, const std::string& kind, const std::string& text, double t) {
      BenchEvent e = makeBenchEvent(severity, kind, text, t, ticks_done);
      events->publish(e);
    };

    ProcessGroup services;
    bool stop_is_normal = false;  // `up` ended by SIGINT/SIGTERM
    // Process faults (real time only): services killed or paused on purpose are not failures.
    std::set<std::string> killed_by_fault, down_by_fault;
    auto checkServices = [&](bool stopping) {
      for (const auto& e : services.poll()) {
        if (killed_by_fault.erase(e.name) && !e.exited) continue;  // the process fault's own SIGKILL/SIGTERM
        if (!stopping || !e.ok()) outcome.fail(1, "service " + e.name + " " + e.describe());
      }
      for (const auto& s : rec.lostFor(std::chrono::duration_cast<Clock::duration>(
               std::chrono::duration<double>(bench.liveliness_timeout_s))))
        if (!stopping && !down_by_fault.count(s)) outcome.fail(1, "service " + s + " lost DDS liveliness (hung or killed)");
      if (shutdownRequested()) {
        if (opt.until_stopped)
          stop_is_normal = true;  // `up`: Ctrl-C, SIGTERM or `scvbench down` is how it ends
        else
          outcome.fail(1, "interrupted");
      }
      return outcome.code == 0;
    };

    auto serviceArgv = [&](const std::string& name) -> std::vector<std::string> {
      return {(fs::path(opt.bin_dir) / ("scv-" + name)).string(), "--scenario", resolved_path.string(), "--domain",
              std::to_string(domain), "--mode", toString(mode), "--run-dir", dir.string(), "--qos", qos};
    };
    try {
      for (const char* name : kServiceNames)
        services.spawn(name, serviceArgv(name), (dir / "logs" / (std::string(name) + ".log")).string());
    } catch (const std::exception& e) {
      outcome.fail(1, e.what());
    }
    log << "scvbench run: " << scenario.name << " (" << toString(mode) << ", " << n_ticks << " ticks of " << dt * 1e3
        << " ms, DDS domain " << domain << ") -> " << dir.string() << "\n";

    // ---- start-up: every service ready and every topic matched
    const auto startup_deadline = Clock::now() + std::chrono::duration<double>(bench.startup_timeout_s);
    std::vector<std::string> not_ready;
    while (outcome.code == 0 && checkServices(false)) {
      if (rec.allReady(not_ready) && rec.dataMatched() && clock->matchedReaders() >= 5) break;
      if (Clock::now() > startup_deadline) {
        std::string list;
        for (auto& s : not_ready) list += (list.empty() ? "" : ", ") + s;
        outcome.fail(1, "services not ready within " + std::to_string(bench.startup_timeout_s) +
                            " s (not ready: " + (list.empty() ? "topics not matched" : list) + ")");
        break;
      }
      notify.waitFor(std::chrono::milliseconds(20));
    }

    auto progress = [&, last = Clock::now() - std::chrono::seconds(1)](double t, bool final_line) mutable {
      if (!opt.progress) return;
      if (!final_line && Clock::now() - last < std::chrono::milliseconds(250)) return;
      last = Clock::now();
      log << "\r  " << toString(mode) << "  t = " << std::fixed << std::setprecision(3) << t << " / "
          << scenario.duration_s << " s" << std::defaultfloat << std::flush;
      if (final_line) log << "\n";
    };

    // ---- the run
    const auto loop0 = Clock::now();
    if (outcome.code == 0) {
      event(0, "run_started", scenario.name + " " + toString(mode), 0.0);
      if (mode == Mode::kLockstep) {
        TickBarrier barrier(std::vector<std::string>(std::begin(kServiceNames), std::end(kServiceNames)));
        // Process faults (process.kill, with a restart after duration_s; validated above) act
        // between ticks: after the barrier of k-1, before BenchClock(k). The killed service's topic
        // then gets, every tick until its restart, a mark from the supervisor with its count
        // unchanged ("no sample this tick"), so its readers and the recorder proceed and react as
        // they do to a lost writer in real time.
        scv::faults::ProcessFaultApplier process_faults(fault_specs);
        const std::map<std::string, std::string> topic_of = {
            {"plant", "truth"}, {"sensor-emulator", "sensor"}, {"mpc", "command"}, {"actuator-gateway", "actuator"}};
        const std::map<std::string, std::string> input_of = {
            {"plant", "actuator"}, {"sensor-emulator", "truth"}, {"mpc", "sensor"}, {"actuator-gateway", "command"}};
        int lockstep_restarts = 0;
        std::map<std::string, std::unique_ptr<Writer<TopicMark>>> marks_for_stopped;  // topic -> writer
        for (int64_t k = 0; k < n_ticks && outcome.code == 0; ++k) {
          const double t_k = tickTime(k, dt);
          std::vector<scv::faults::FaultEvent> pev;
          for (const auto& a : process_faults.step(t_k, &pev)) {
            if (a.action == scv::faults::ProcessAction::kRestart) {
              // A new process joins at tick k: it takes its input from tick k on and continues its
              // topic's count (both final: all of tick k-1 is recorded), and is in the barrier again
              // once it is ready (its readers and writers matched, ServiceNode) and before
              // BenchClock(k); the supervisor's marks for its topic stop.
              const std::string& out_topic = topic_of.at(a.service);
              const std::string& in_topic = input_of.at(a.service);
              std::vector<std::string> argv = serviceArgv(a.service);
              argv.insert(argv.end(), {"--resume", std::to_string(k) + ":" + std::to_string(rec.markedCount(in_topic)) +
                                                       ":" + std::to_string(rec.markedCount(out_topic))});
              rec.forgetStatus(a.service);
              try {
                services.spawn(a.service, argv,
                               (dir / "logs" / (a.service + ".restart" + std::to_string(++lockstep_restarts) + ".log")).string());
              } catch (const std::exception& e) {
                outcome.fail(1, "cannot restart " + a.service + ": " + e.what());
                break;
              }
              const auto until = Clock::now() + std::chrono::duration<double>(bench.startup_timeout_s);
              while (outcome.code == 0 && checkServices(false) && !rec.readyAgain(a.service)) {
                if (Clock::now() > until) {
                  outcome.fail(1, "restarted " + a.service + " not ready within " + std::to_string(bench.startup_timeout_s) + " s");
                  break;
                }
                notify.waitFor(std::chrono::milliseconds(5));
              }
              marks_for_stopped.erase(out_topic);
              barrier.add(a.service);
              down_by_fault.erase(a.service);
              continue;
            }
            if (a.action != scv::faults::ProcessAction::kKill) continue;  // validated: kill, restart
            killed_by_fault.insert(a.service);
            down_by_fault.insert(a.service);
            services.signal(a.service, a.signal ? a.signal : SIGKILL);
            // gone before BenchClock(k): it does nothing of tick k (checkServices reaps it)
            for (const auto until = Clock::now() + std::chrono::seconds(5); checkServices(false) && Clock::now() < until;) {
              const auto up = services.running();
              if (std::find(up.begin(), up.end(), a.service) == up.end()) break;
              std::this_thread::sleep_for(std::chrono::milliseconds(2));
            }
            barrier.remove(a.service);
            const std::string& topic = topic_of.at(a.service);
            auto w = participant.makeWriter<TopicMark>(topicMarkName(topic));
            // its readers (the topic's reader service and the recorder) before the first mark
            w->waitMatched(2, std::chrono::seconds(10));
            marks_for_stopped[topic] = std::move(w);
          }
          for (const auto& e : pev) event(0, e.benchKind(), e.benchText(), e.t_s);
          barrier.begin(k);
          BenchClock c;
          c.header().t_s(tickTime(k, dt));
          c.header().tick(k);
          c.dt_s(dt);
          c.phase(static_cast<int>(ClockPhase::kRun));
          if (!clock->publish(c)) {
            outcome.fail(1, "cannot publish the bench clock");
            break;
          }
          for (const auto& [topic, w] : marks_for_stopped) {
            TopicMark m;
            m.header().t_s(t_k);
            m.header().tick(k);
            m.topic(topic);
            m.published(rec.markedCount(topic));  // all of tick k-1 is recorded: the count is final
            if (!w->publish(m)) outcome.fail(1, "cannot publish the " + topic + " mark of tick " + std::to_string(k));
          }
          const auto tick_deadline = Clock::now() + std::chrono::duration<double>(bench.tick_timeout_s);
          std::string mark_error;
          while (true) {
            while (auto a = rec.acks().waitNext(std::chrono::milliseconds(0))) {
              try {
                barrier.ack(a->service().to_string(), a->header().tick());
              } catch (const ProtocolError& e) {
                outcome.fail(1, std::string("lockstep protocol: ") + e.what());
              }
            }
            const bool recorded = rec.tickRecorded(k, &mark_error);
            if (!mark_error.empty()) {
              outcome.fail(1, "lockstep protocol: " + mark_error);
              break;
            }
            if (barrier.complete() && recorded) break;
            if (!checkServices(false)) break;
            if (Clock::now() > tick_deadline) {
              std::string list;
              for (auto& s : barrier.missing()) list += (list.empty() ? "" : ", ") + s;
              outcome.fail(1, "tick " + std::to_string(k) + " not answered within " +
                                  std::to_string(bench.tick_timeout_s) + " s by: " +
                                  (list.empty() ? "(recorder missing samples)" : list));
              break;
            }
            notify.waitFor(std::chrono::milliseconds(10));
          }
          if (outcome.code == 0) ticks_done = k + 1;
          progress(tickTime(ticks_done, dt), false);
        }
      } else {
        // Real time: one start sample carrying the common epoch (CLOCK_MONOTONIC is system-wide),
        // then every service runs on its own timer until the duration is over.
        const int64_t epoch = monotonicNowNs() + 300'000'000;
        BenchClock c;
        c.header().tick(0);
        c.dt_s(dt);
        c.phase(static_cast<int>(ClockPhase::kRun));
        c.epoch_monotonic_ns(epoch);
        clock->publish(c);
        const int64_t end = epoch + static_cast<int64_t>(n_ticks * dt * 1e9) + 100'000'000;
        if (opt.until_stopped) {
          // The state file says "running": publish it once bench time has started, so that a live
          // injection made as soon as it appears is stamped with a bench time > 0 (not queued in
          // the start-up lead and applied at t = 0).
          while (monotonicNowNs() < epoch) std::this_thread::sleep_for(std::chrono::milliseconds(5));
          LiveBenchState st;
          st.pid = ::getpid();
          st.domain = domain;
          st.run_dir = dir.string();
          st.scenario = opt.scenario;
          st.qos = qos;
          try {
            writeLiveState(st);
            log << "scvbench up: bench running (DDS domain " << domain << "); state in " << liveStatePath()
                << "; stop with Ctrl-C or 'scvbench down'\n";
          } catch (const std::exception& e) {
            outcome.fail(1, e.what());
          }
        }
        scv::faults::ProcessFaultApplier process_faults(fault_specs);
        int restarts = 0;
        while (checkServices(false) && monotonicNowNs() < end) {
          if (stop_is_normal) break;
          // process faults: scheduled ones and live ones from the fault-command topic
          const double t_bench = std::max(0.0, (monotonicNowNs() - epoch) * 1e-9);
          for (const auto& c : rec.takeFaultCommands()) {
            scv::faults::FaultCommand cmd;
            cmd.action = c.action() == 1 ? scv::faults::FaultCommand::Action::kClear
                                         : scv::faults::FaultCommand::Action::kInject;
            cmd.spec.id = c.id().to_string();
            cmd.spec.kind = c.kind().to_string();
            cmd.spec.target = c.target().to_string();
            cmd.spec.start_s = c.start_s();
            cmd.spec.duration_s = scv::faults::durationFromIdl(c.duration_s());
            try {
              std::vector<std::pair<std::string, std::string>> kv;
              for (const auto& p : c.params()) kv.emplace_back(p.key().to_string(), p.value().to_string());
              cmd.spec.params = scv::faults::paramsFromKeyValues(kv);
              process_faults.handle(cmd, t_bench);
            } catch (const std::exception&) {
              // not a process fault the supervisor could apply; the services report their own
            }
          }
          std::vector<scv::faults::FaultEvent> pev;
          for (const auto& a : process_faults.step(t_bench, &pev)) {
            using scv::faults::ProcessAction;
            if (a.action == ProcessAction::kKill) {
              killed_by_fault.insert(a.service);
              down_by_fault.insert(a.service);
              services.signal(a.service, a.signal ? a.signal : SIGKILL);
            } else if (a.action == ProcessAction::kPause) {
              down_by_fault.insert(a.service);
              services.signal(a.service, SIGSTOP);
            } else if (a.action == ProcessAction::kResume) {
              services.signal(a.service, SIGCONT);
              down_by_fault.erase(a.service);
            } else if (a.action == ProcessAction::kRestart) {
              // a new process joins the running bench on the common epoch (it missed the start sample)
              std::vector<std::string> argv = serviceArgv(a.service);
              argv.insert(argv.end(), {"--epoch", std::to_string(epoch)});
              try {
                services.spawn(a.service, argv,
                               (dir / "logs" / (a.service + ".restart" + std::to_string(++restarts) + ".log")).string());
              } catch (const std::exception& e) {
                outcome.fail(1, "cannot restart " + a.service + ": " + e.what());
              }
              down_by_fault.erase(a.service);
            }
          }
          for (const auto& e : pev) event(0, e.benchKind(), e.benchText(), e.t_s);
          const double t = std::max(0.0, (monotonicNowNs() - epoch) * 1e-9);
          progress(std::min(t, scenario.duration_s), false);
          notify.waitFor(std::chrono::milliseconds(20));
        }
        if (opt.until_stopped) removeLiveState(::getpid());
        if (outcome.code == 0)
          ticks_done = std::clamp<int64_t>(static_cast<int64_t>((monotonicNowNs() - epoch) * 1e-9 / dt), 0, n_ticks);
      }
      result.loop_wall_s = std::chrono::duration<double>(Clock::now() - loop0).count();
      progress(tickTime(ticks_done, dt), true);
      if (outcome.code == 0)
        event(0, "run_completed", scenario.name, tickTime(ticks_done, dt));
      else
        event(2, "run_failed", outcome.error, tickTime(ticks_done, dt));
    }

    // ---- stop: tell the services, give them the grace period, then SIGTERM/SIGKILL what is left
    for (const auto& s : down_by_fault) services.signal(s, SIGCONT);  // a paused one must hear the stop
    {
      BenchClock c;
      c.header().t_s(tickTime(ticks_done, dt));
      c.header().tick(ticks_done);
      c.dt_s(dt);
      c.phase(static_cast<int>(ClockPhase::kStop));
      clock->publish(c);
      const auto grace = std::chrono::duration<double>(bench.shutdown_grace_s);
      const auto deadline = Clock::now() + grace;
      while (!services.running().empty() && Clock::now() < deadline) {
        checkServices(true);
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      }
      for (const auto& e : services.stop(std::chrono::duration_cast<std::chrono::milliseconds>(grace) / 2))
        if (!e.ok()) outcome.fail(1, "service " + e.name + " " + e.describe() + " while stopping");
      events->waitAcknowledged(std::chrono::milliseconds(500));
    }
    rec.flush();
    if (mode == Mode::kLockstep) rec.writeHopLatency(dir / "hop_latency.csv");
    final_status = rec.lastStatus();
    truths = rec.truths();
    commands = rec.commands();
    bench_events = rec.events();
    rows = rec.rowCounts();
  }  // recorder, participant and CSV files closed here (everything flushed)

  result.ticks_done = ticks_done;
  result.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  result.exit_code = outcome.code;
  result.error = outcome.error;

  // ---- summary.json (also for a failed run: what was recorded up to the failure)
  try {
    scv::hil::RunSummary sum = computeSummary(scenario, mode, truths, commands);
    scv::common::Json j = scv::hil::summaryToJson(sum);
    long misses = 0;
    scv::common::Json by_service = scv::common::Json::object();
    for (const char* s : kServiceNames) {
      auto it = final_status.find(s);
      long m = it == final_status.end() ? 0 : static_cast<long>(it->second.deadline_misses());
      by_service.set(s, m);
      misses += m;
    }
    // Every service's periods whose work ended past their deadline (real time; 0 in lockstep).
    j.set("deadline_misses", misses);
    j.set("deadline_misses_by_service", by_service);
    j.set("completed", outcome.code == 0);
    j.set("failure", outcome.error.empty() ? scv::common::Json() : scv::common::Json(outcome.error));
    j.set("scenario", scenario.name);
    j.set("mode", toString(mode));
    j.set("realtime_priority", rt_sched ? bench.realtime_priority : 0);  // SCHED_FIFO priority, 0: off
    j.set("domain", domain);
    j.set("ticks", static_cast<long>(n_ticks));
    j.set("ticks_done", ticks_done);
    j.set("wall_time_s", result.wall_s);
    j.set("loop_wall_time_s", result.loop_wall_s);
    // speed of the clocked part of the run (start-up and shutdown excluded)
    j.set("simulated_s_per_wall_s", result.loop_wall_s > 0 ? tickTime(ticks_done, dt) / result.loop_wall_s : 0.0);
    scv::common::Json rec_rows = scv::common::Json::object();
    for (const auto& [file, n] : rows) rec_rows.set(file, static_cast<unsigned long long>(n));
    j.set("recorded_rows", rec_rows);
    j.set("faults", faultLedgerJson(bench_events));
    j.set("config", scv::hil::yamlToJson(scenario.resolved));
    scv::common::writeJsonFile((dir / "summary.json").string(), j);
  } catch (const std::exception& e) {
    log << "scvbench run: cannot write summary.json: " << e.what() << "\n";
    if (result.exit_code == 0) result.exit_code = 1, result.error = e.what();
  }

  if (result.exit_code == 0)
    log << "scvbench run: completed " << ticks_done << " ticks in " << std::setprecision(3) << result.wall_s
        << " s; results in " << dir.string() << "\n";
  else
    log << "scvbench run: FAILED: " << result.error << " (after " << ticks_done
        << " ticks); what was recorded is in " << dir.string() << "\n";
  return result;
}

}  // namespace scv::supervisor
