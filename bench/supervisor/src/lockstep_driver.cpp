#include "scv/supervisor/lockstep_driver.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <thread>

#include "scv/supervisor/bench_map.hpp"

namespace scv::supervisor {
using namespace scv::dds;
using Clock = Session::Clock;

LockstepDriver::LockstepDriver(Session& s)
    : s_(s),
      barrier_(std::vector<std::string>(std::begin(scv::hil::kServiceNames), std::end(scv::hil::kServiceNames))),
      process_faults_(s.input().faults) {}

void LockstepDriver::run() {
  const double dt = s_.input().scenario.tickPeriod();
  for (int64_t k = 0; k < s_.input().scenario.ticks() && s_.ok(); ++k) {
    applyProcessFaults(k);
    if (!startTick(k)) break;
    awaitTick(k);
    if (s_.ok()) s_.setTicksDone(k + 1);
    s_.progress(tickTime(s_.ticksDone(), dt), false);
  }
}

void LockstepDriver::applyProcessFaults(int64_t k) {
  std::vector<scv::faults::FaultEvent> pev;
  for (const auto& a : process_faults_.step(tickTime(k, s_.input().scenario.tickPeriod()), &pev)) {
    if (a.action == scv::faults::ProcessAction::kRestart) {
      if (!restart(a.service, k)) break;
    } else if (a.action == scv::faults::ProcessAction::kKill) {  // validated: kill, restart
      kill(a.service, a.signal);
    }
  }
  for (const auto& e : pev) s_.event(0, e.benchKind(), e.benchText(), e.t_s);
}

// A new process joins at tick k: it takes its input from tick k on and continues its topic's count
// (both final: all of tick k-1 is recorded), and is in the barrier again once it is ready (its
// readers and writers matched, ServiceNode) and before BenchClock(k); the supervisor's marks for
// its topic stop.
bool LockstepDriver::restart(const std::string& service, int64_t k) {
  Recorder& rec = s_.recorder();
  const ServiceWiring& w = wiringOf(service);
  const std::string resume = std::to_string(k) + ":" + std::to_string(rec.markedCount(w.reads)) + ":" +
                             std::to_string(rec.markedCount(w.publishes));
  rec.forgetStatus(service);
  if (!s_.restart(service, {"--resume", resume})) return false;
  const double timeout_s = s_.input().bench.startup_timeout_s;
  const auto until = Clock::now() + std::chrono::duration<double>(timeout_s);
  while (s_.ok() && s_.check(false) && !rec.readyAgain(service)) {
    if (Clock::now() > until) {
      s_.fail(1, "restarted " + service + " not ready within " + std::to_string(timeout_s) + " s");
      break;
    }
    s_.notifier().waitFor(std::chrono::milliseconds(5));
  }
  marks_for_stopped_.erase(w.publishes);
  barrier_.add(service);
  s_.markUp(service);
  return true;
}

// Gone before BenchClock(k): it does nothing of tick k (check() reaps it).
void LockstepDriver::kill(const std::string& service, int signal) {
  s_.killByFault(service, signal);
  for (const auto until = Clock::now() + std::chrono::seconds(5); s_.check(false) && Clock::now() < until;) {
    const auto up = s_.services().running();
    if (std::find(up.begin(), up.end(), service) == up.end()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  barrier_.remove(service);
  const char* topic = wiringOf(service).publishes;
  auto w = s_.participant().makeWriter<TopicMark>(topicMarkName(topic));
  // its readers (the topic's reader service and the recorder) before the first mark
  w->waitMatched(2, std::chrono::seconds(10));
  marks_for_stopped_[topic] = std::move(w);
}

bool LockstepDriver::startTick(int64_t k) {
  const double t_k = tickTime(k, s_.input().scenario.tickPeriod());
  barrier_.begin(k);
  if (!s_.publishClock(k, t_k, ClockPhase::kRun)) {
    s_.fail(1, "cannot publish the bench clock");
    return false;
  }
  for (const auto& [topic, w] : marks_for_stopped_) {
    TopicMark m;
    m.header().t_s(t_k);
    m.header().tick(k);
    m.topic(topic);
    m.published(s_.recorder().markedCount(topic));  // all of tick k-1 is recorded: the count is final
    if (!w->publish(m)) s_.fail(1, "cannot publish the " + topic + " mark of tick " + std::to_string(k));
  }
  return true;
}

void LockstepDriver::awaitTick(int64_t k) {
  const double timeout_s = s_.input().bench.tick_timeout_s;
  const auto deadline = Clock::now() + std::chrono::duration<double>(timeout_s);
  std::string mark_error;
  while (true) {
    while (auto a = s_.recorder().acks().waitNext(std::chrono::milliseconds(0))) {
      try {
        barrier_.ack(a->service().to_string(), a->header().tick());
      } catch (const ProtocolError& e) {
        s_.fail(1, std::string("lockstep protocol: ") + e.what());
      }
    }
    const bool recorded = s_.recorder().tickRecorded(k, &mark_error);
    if (!mark_error.empty()) {
      s_.fail(1, "lockstep protocol: " + mark_error);
      break;
    }
    if (barrier_.complete() && recorded) break;
    if (!s_.check(false)) break;
    if (Clock::now() > deadline) {
      std::string list;
      for (auto& m : barrier_.missing()) list += (list.empty() ? "" : ", ") + m;
      s_.fail(1, "tick " + std::to_string(k) + " not answered within " + std::to_string(timeout_s) +
                     " s by: " + (list.empty() ? "(recorder missing samples)" : list));
      break;
    }
    s_.notifier().waitFor(std::chrono::milliseconds(10));
  }
}

}  // namespace scv::supervisor
