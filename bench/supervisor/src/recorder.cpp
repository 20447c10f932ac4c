#include "scv/supervisor/recorder.hpp"

#include <algorithm>

#include "scv/hil/bench_settings.hpp"
#include "scv/supervisor/bench_map.hpp"

namespace fs = std::filesystem;

namespace scv::supervisor {
using namespace scv::dds;

void Notifier::notify() {
  {
    std::lock_guard lk(m_);
    ++gen_;
  }
  cv_.notify_all();
}

void Notifier::waitFor(std::chrono::milliseconds d) {
  std::unique_lock lk(m_);
  uint64_t g = gen_;
  cv_.wait_for(lk, d, [&] { return gen_ != g; });
}

Recorder::Recorder(Participant& p, const fs::path& dir, Notifier& notify, bool lockstep)
    : p_(p), dir_(dir), notify_(notify), lockstep_(lockstep) {
  for (const char* topic : kDataTopics) gates_.emplace(topic, TopicTickGate(topic));
  timing_ = std::make_unique<CsvFile>((dir / run_file::kTiming).string(), timingCsvHeader());
  truth_ = record<PlantTruth>([this](const PlantTruth& s) {
    std::lock_guard lk(m_);
    truths_.push_back(s);
    onDataSample(topic::kTruth, s.header());
  });
  sensor_ = record<SensorSample>([this](const SensorSample& s) {
    arrival(rx_sensor_, s.header().tick());
    std::lock_guard lk(m_);
    onDataSample(topic::kSensor, s.header());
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
    onDataSample(topic::kCommand, c.header());
  });
  actuator_ = record<ActuatorState>([this](const ActuatorState& a) {
    arrival(rx_actuator_, a.header().tick());
    std::lock_guard lk(m_);
    actuators_.push_back(a);
    onDataSample(topic::kActuator, a.header());
  });
  // Lockstep: the writers' marks tell how many samples of each data topic a tick brought (one
  // DDS topic per data topic, all recorded to topic_mark.csv).
  mark_file_ = std::make_unique<CsvFile>((dir / TopicTraits<TopicMark>::kCsvFile).string(), csvHeader<TopicMark>());
  files_.push_back(mark_file_.get());
  auto on_mark = [this](const TopicMark& m) {
    std::lock_guard lk(m_);
    onMark(m.topic().to_string(), m.header().tick(), m.published());
  };
  for (const char* topic : kDataTopics)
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
        if (s.state() == static_cast<int>(ServiceState::kFailed) && failed_service_.empty())
          failed_service_ = s.service().to_string() + ": " + s.message().to_string();
      },
      false,
      [this](int alive_change, int not_alive_change, const Reader<ServiceStatus>::Handle& h) {
        std::lock_guard lk(m_);
        auto it = writer_service_.find(h);
        const std::string service = it != writer_service_.end() ? it->second : std::string("unknown service");
        if (not_alive_change > 0) lost_since_.emplace(service, Clock::now());
        if (alive_change > 0) lost_since_.erase(service);
      });
  flusher_ = std::thread([this] { flushLoop(); });
}

Recorder::~Recorder() {
  {
    std::lock_guard lk(flush_m_);
    flush_quit_ = true;
  }
  flush_cv_.notify_all();
  flusher_.join();
}

void Recorder::flushLoop() {
  // A quarter of the files' interval: a line is on disk at most 1.25 intervals after it arrived.
  std::unique_lock lk(flush_m_);
  while (!flush_cv_.wait_for(lk, std::chrono::milliseconds(50), [this] { return flush_quit_; })) {
    for (auto* f : files_) f->flushIfDue();
    timing_->flushIfDue();
  }
}

Recording Recorder::recording() {
  std::lock_guard lk(m_);
  return {truths_, commands_, events_, last_status_, rowCounts(), actuators_};
}

std::vector<FaultCommand> Recorder::takeFaultCommands() {
  std::lock_guard lk(m_);
  std::vector<FaultCommand> r;
  r.swap(fault_commands_);
  return r;
}

void Recorder::forgetStatus(const std::string& service) {
  std::lock_guard lk(m_);
  last_status_.erase(service);
}

bool Recorder::readyAgain(const std::string& service) {
  std::lock_guard lk(m_);
  auto it = last_status_.find(service);
  return it != last_status_.end() && it->second.state() >= static_cast<int>(ServiceState::kReady) &&
         it->second.ticks_done() == 0;
}

std::vector<std::string> Recorder::lostFor(Clock::duration grace) {
  std::lock_guard lk(m_);
  std::vector<std::string> l;
  for (const auto& [service, since] : lost_since_)
    if (Clock::now() - since > grace) l.push_back(service);
  return l;
}

bool Recorder::allReady(std::vector<std::string>& not_ready) {
  std::lock_guard lk(m_);
  not_ready.clear();
  for (const char* s : scv::hil::kServiceNames) {
    auto it = last_status_.find(s);
    if (it == last_status_.end() || it->second.state() < static_cast<int>(ServiceState::kReady)) not_ready.push_back(s);
  }
  return not_ready.empty();
}

bool Recorder::dataMatched() const {
  constexpr int kServices = static_cast<int>(kWiring.size());
  return truth_->reader->matchedWriters() >= 1 && sensor_->reader->matchedWriters() >= 1 &&
         command_->reader->matchedWriters() >= 1 && actuator_->reader->matchedWriters() >= 1 &&
         ack_->reader->matchedWriters() >= kServices && status_->reader->matchedWriters() >= kServices &&
         (!lockstep_ ||
          std::all_of(marks_.begin(), marks_.end(), [](const auto& m) { return m->reader->matchedWriters() >= 1; }));
}

bool Recorder::tickRecorded(int64_t k, std::string* error) {
  std::lock_guard lk(m_);
  if (!mark_error_.empty()) {
    *error = mark_error_;
    return false;
  }
  for (const auto& [topic, g] : gates_)
    if (!g.complete(k)) return false;
  return true;
}

uint64_t Recorder::markedCount(const std::string& topic) {
  std::lock_guard lk(m_);
  return gate(topic).lastMarkedCount();
}

Reader<TickAck>& Recorder::acks() { return *ack_->reader; }

void Recorder::writeHopLatency(const fs::path& path) {
  std::lock_guard lk(m_);
  std::unique_ptr<CsvFile> file;
  try {
    file = std::make_unique<CsvFile>(path.string(), "tick,sensor_to_command_us,command_to_actuator_us");
  } catch (const std::exception& e) {
    if (write_error_.empty()) write_error_ = e.what();
    return;
  }
  CsvFile& f = *file;
  const size_t n = std::min({rx_sensor_.size(), rx_command_.size(), rx_actuator_.size()});
  for (size_t k = 0; k < n; ++k) {
    if (!rx_sensor_[k] || !rx_command_[k] || !rx_actuator_[k]) continue;
    std::string row;
    appendNumber(row, static_cast<long long>(k));
    row += ',';
    appendNumber(row, (rx_command_[k] - rx_sensor_[k]) * 1e-3);
    row += ',';
    appendNumber(row, (rx_actuator_[k] - rx_command_[k]) * 1e-3);
    if (!f.writeLine(row)) break;
  }
  if (!f.close() && write_error_.empty()) write_error_ = f.error();
}

void Recorder::flush() {
  for (auto* f : files_) f->flush();
  timing_->flush();
}

std::string Recorder::writeError() const {
  for (auto* f : files_)
    if (std::string e = f->error(); !e.empty()) return e;
  if (std::string e = timing_->error(); !e.empty()) return e;
  std::lock_guard lk(m_);
  return write_error_;
}

std::string Recorder::failedService() const {
  std::lock_guard lk(m_);
  return failed_service_;
}

std::vector<std::pair<std::string, uint64_t>> Recorder::rowCounts() const {
  std::vector<std::pair<std::string, uint64_t>> r;
  for (auto* f : files_) r.emplace_back(fs::path(f->path()).filename().string(), f->lines());
  r.emplace_back(run_file::kTiming, timing_->lines());
  return r;
}

void Recorder::arrival(std::vector<int64_t>& v, int64_t tick) {
  const int64_t now = monotonicNowNs();
  std::lock_guard lk(m_);
  if (tick < 0 || tick > 10'000'000) return;
  if (v.size() <= static_cast<size_t>(tick)) v.resize(tick + 1, 0);
  v[tick] = now;
}

// A data sample of `topic` arrived: it counts towards its tick, and the tick's last sample carries
// the writer's mark (mark_tick >= 0); under m_.
template <class Header>
void Recorder::onDataSample(const std::string& topic, const Header& h) {
  gate(topic).onSample();
  if (h.mark_tick() >= 0) onMark(topic, h.mark_tick(), h.mark_published());
}

// A writer's mark of tick (on its last sample of the tick, or a TopicMark); under m_.
void Recorder::onMark(const std::string& topic, int64_t tick, uint64_t published) {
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
std::unique_ptr<Recorder::Channel<T>> Recorder::record(std::function<void(const T&)> keep, bool queue,
                                                       typename Reader<T>::LivelinessCallback on_liveliness,
                                                       const std::string& topic_name, CsvFile* shared_file) {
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

}  // namespace scv::supervisor
