#include "scv/dds/service_node.hpp"

#include "scv/dds/periodic_timer.hpp"

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <stdexcept>

namespace scv::dds {

Mode parseMode(const std::string& s) {
  if (s == "lockstep") return Mode::kLockstep;
  if (s == "realtime") return Mode::kRealtime;
  throw std::invalid_argument("mode must be lockstep or realtime, got '" + s + "'");
}
const char* toString(Mode m) { return m == Mode::kLockstep ? "lockstep" : "realtime"; }

ServiceArgs parseServiceArgs(int argc, char** argv) {
  ServiceArgs a;
  for (int i = 1; i < argc; ++i) {
    std::string opt = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw std::invalid_argument(opt + " needs a value");
      return argv[++i];
    };
    if (opt == "--scenario")
      a.scenario = value();
    else if (opt == "--domain") {
      std::string v = value();
      char* end = nullptr;
      long d = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end || d < 0 || d > 232)
        throw std::invalid_argument("--domain must be 0..232, got '" + v + "'");
      a.domain = static_cast<int>(d);
    } else if (opt == "--mode")
      a.mode = parseMode(value());
    else if (opt == "--run-dir")
      a.run_dir = value();
    else if (opt == "--qos")
      a.qos = value();
    else if (opt == "--security-dir")
      a.security_dir = value();
    else if (opt == "--remote-clock")
      a.remote_clock = true;
    else if (opt == "--interface" || opt == "--peer" || opt == "--discovery-server") {
      const NetworkConfig n = parseNetworkArgs({opt, value()});
      for (const auto& v : n.interfaces) a.network.interfaces.push_back(v);
      for (const auto& v : n.peers) a.network.peers.push_back(v);
      for (const auto& v : n.servers) a.network.servers.push_back(v);
    } else if (opt == "--epoch") {
      std::string v = value();
      char* end = nullptr;
      long long e = std::strtoll(v.c_str(), &end, 10);
      if (v.empty() || *end || e <= 0)
        throw std::invalid_argument("--epoch must be a positive integer (ns), got '" + v + "'");
      a.epoch_ns = e;
    } else if (opt == "--resume") {
      const std::string v = value();
      long long tick = -1;
      unsigned long long in = 0, out = 0;
      int used = 0;
      if (std::sscanf(v.c_str(), "%lld:%llu:%llu%n", &tick, &in, &out, &used) != 3 ||
          used != static_cast<int>(v.size()) || tick < 1 || v.find('-') != std::string::npos)
        throw std::invalid_argument("--resume must be TICK:INPUT_COUNT:OUTPUT_COUNT (TICK >= 1, counts >= 0), got '" +
                                    v + "'");
      a.resume_tick = tick;
      a.resume_input_count = in;
      a.resume_output_count = out;
    } else
      throw std::invalid_argument("unknown option '" + opt + "'");
  }
  if (a.scenario.empty()) throw std::invalid_argument("--scenario is required");
  if (a.domain < 0) throw std::invalid_argument("--domain is required");
  return a;
}

namespace {
volatile std::sig_atomic_t g_shutdown = 0;
extern "C" void onShutdownSignal(int) { g_shutdown = 1; }
}  // namespace

void installShutdownHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onShutdownSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
}
bool shutdownRequested() { return g_shutdown != 0; }
void requestShutdown() { g_shutdown = 1; }

ServiceNode::ServiceNode(const std::string& name, const ServiceArgs& args, bool follows_clock,
                         const DataPeriods& periods)
    : name_(name), args_(args), follows_clock_(follows_clock) {
  participant_ =
      std::make_unique<Participant>(args.domain, name, args.qos, args.network, SecurityConfig{args.security_dir, name});
  participant_->setDataPeriods(periods);
  // real time: every data input watched by its DDS deadline (lockstep: virtual time pauses)
  if (args.mode == Mode::kRealtime) participant_->requestInputDeadlines();
  ack_ = participant_->makeWriter<TickAck>();
  status_ = participant_->makeWriter<ServiceStatus>();
  clock_ = participant_->makeReader<BenchClock>();
  clock_->start(
      [this](const BenchClock& c, const Reader<BenchClock>::Handle&) {
        if (c.phase() == static_cast<int>(ClockPhase::kStop)) {
          stop_seen_ = true;
        }
      },
      {}, follows_clock_);
  status_sample_.service(name);
  status_sample_.state(static_cast<int>(ServiceState::kStarting));
  hb_ = std::thread([this] { heartbeatLoop(); });
}

ServiceNode::~ServiceNode() {
  hb_quit_ = true;
  if (hb_.joinable()) hb_.join();
  // The final status (state stopping, totals) must reach the supervisor before we go.
  publishStatus();
  status_->waitAcknowledged(std::chrono::milliseconds(300));
  clock_.reset();
  status_.reset();
  ack_.reset();
  participant_.reset();
}

std::optional<BenchClock> ServiceNode::waitClock() {
  while (!shutdownRequested()) {
    if (auto c = clock_->waitNext(kPollSlice)) return c;
  }
  return std::nullopt;
}

std::optional<BenchClock> ServiceNode::waitStart() {
  if (args_.epoch_ns > 0) {  // restarted into a running bench: its start sample is long gone
    BenchClock c;
    c.header().tick(0);
    c.phase(static_cast<int>(ClockPhase::kRun));
    c.epoch_monotonic_ns(args_.epoch_ns);
    return c;
  }
  while (auto c = waitClock()) {
    if (c->phase() == static_cast<int>(ClockPhase::kStop)) return c;
    if (c->epoch_monotonic_ns() > 0) {
      if (args_.remote_clock && c->sent_monotonic_ns() > 0)
        c->epoch_monotonic_ns(monotonicNowNs() + (c->epoch_monotonic_ns() - c->sent_monotonic_ns()));
      return c;
    }
  }
  return std::nullopt;
}

bool ServiceNode::stopReceived() { return stop_seen_.load(); }

void ServiceNode::waitStop() {
  while (!stop_seen_ && !shutdownRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(10));
}

void ServiceNode::ackTick(int64_t tick, double t) {
  TickAck a;
  a.header().t_s(t);
  a.header().tick(tick);
  a.service(name_);
  if (!ack_->publish(a)) throw DdsError(name_ + ": cannot publish tick ack " + std::to_string(tick));
}

void ServiceNode::setState(ServiceState s, const std::string& message) {
  // Ready means every sample this service sends will reach the supervisor: the ack and status
  // writers must have matched its readers (matching is not symmetric in time).
  if (s == ServiceState::kReady) {
    ack_->waitMatched(1, std::chrono::seconds(30));
    status_->waitMatched(1, std::chrono::seconds(30));
  }
  {
    std::lock_guard lk(status_m_);
    status_sample_.state(static_cast<int>(s));
    status_sample_.message(message.substr(0, 255));
  }
  publishStatus();
}

void ServiceNode::setProgress(uint64_t ticks_done, uint64_t deadline_misses, double last_period_s, double t) {
  std::lock_guard lk(status_m_);
  status_sample_.ticks_done(ticks_done);
  status_sample_.deadline_misses(deadline_misses);
  status_sample_.last_period_s(last_period_s);
  status_sample_.header().t_s(t);
  status_sample_.header().tick(static_cast<int64_t>(ticks_done));
}

void ServiceNode::publishStatus() {
  std::lock_guard lk(status_m_);
  ServiceStatus s = status_sample_;
  status_->publish(s);
}

void ServiceNode::logPeriod(int64_t period, int64_t wake_latency_ns, int64_t interval_ns, bool missed) {
  if (period_log_failed_) return;
  std::string error;
  if (!period_log_) {
    try {
      period_log_ = std::make_unique<CsvFile>(args_.run_dir + "/" + periodLogFile(name_),
                                              "period,wake_latency_us,interval_us,deadline_missed");
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  if (period_log_) {
    std::string row;
    appendNumber(row, static_cast<long long>(period));
    row += ',';
    appendNumber(row, wake_latency_ns * 1e-3);
    row += ',';
    appendNumber(row, interval_ns * 1e-3);
    row += missed ? ",1" : ",0";
    if (!period_log_->writeLine(row)) error = period_log_->error();
  }
  if (error.empty()) return;
  // The service goes on with its periods (stopping on its own would look like a crash); the
  // supervisor ends the run on this state, naming the file.
  period_log_failed_ = true;
  std::cerr << "scv-" << name_ << ": cannot record " << error << "\n";
  setState(ServiceState::kFailed, "cannot record " + error);
}

void ServiceNode::heartbeatLoop() {
  while (!hb_quit_) {
    publishStatus();
    for (int i = 0; i < 10 && !hb_quit_; ++i) {
      if (i % 5 == 0) participant_->assertDataWriterLiveliness();  // every 50 ms (lease 200 ms)
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
  }
}

}  // namespace scv::dds
