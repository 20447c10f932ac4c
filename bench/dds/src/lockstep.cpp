#include "scv/dds/lockstep.hpp"

#include <algorithm>
#include <cmath>

namespace scv::dds {

TickBarrier::TickBarrier(std::vector<std::string> services) : services_(std::move(services)) {
  if (services_.empty()) throw ProtocolError("TickBarrier: no services");
}

void TickBarrier::begin(int64_t tick) {
  if (tick_ >= 0 && tick != tick_ + 1)
    throw ProtocolError("TickBarrier: tick " + std::to_string(tick) + " does not follow " + std::to_string(tick_));
  if (tick_ >= 0 && !complete()) throw ProtocolError("TickBarrier: tick " + std::to_string(tick_) + " not complete");
  tick_ = tick;
  answered_ = std::move(early_);
  early_.clear();
}

void TickBarrier::ack(const std::string& service, int64_t tick) {
  if (std::find(services_.begin(), services_.end(), service) == services_.end())
    throw ProtocolError("tick ack from unknown service '" + service + "'");
  std::set<std::string>* into = nullptr;
  if (tick == tick_)
    into = &answered_;
  else if (tick == tick_ + 1)
    into = &early_;
  else
    throw ProtocolError("tick ack of " + service + " for tick " + std::to_string(tick) + " while at tick " +
                        std::to_string(tick_));
  if (!into->insert(service).second)
    throw ProtocolError("duplicate tick ack of " + service + " for tick " + std::to_string(tick));
}

bool TickBarrier::complete() const { return answered_.size() == services_.size(); }

void TickBarrier::remove(const std::string& service) {
  auto it = std::find(services_.begin(), services_.end(), service);
  if (it == services_.end()) throw ProtocolError("TickBarrier: cannot remove unknown service '" + service + "'");
  services_.erase(it);
  answered_.erase(service);
  early_.erase(service);
}

void TickBarrier::add(const std::string& service) {
  if (std::find(services_.begin(), services_.end(), service) != services_.end())
    throw ProtocolError("TickBarrier: service '" + service + "' is already in the barrier");
  services_.push_back(service);
  answered_.insert(service);  // it had no part in the current tick: that tick stays complete
}

std::vector<std::string> TickBarrier::missing() const {
  std::vector<std::string> m;
  for (const auto& s : services_)
    if (!answered_.count(s)) m.push_back(s);
  return m;
}

void TopicTickGate::onMark(int64_t tick, uint64_t published) {
  if (tick <= last_tick_ || published < last_count_)
    throw ProtocolError("topic " + topic_ + ": mark of tick " + std::to_string(tick) + " (" +
                        std::to_string(published) + " published) after the mark of tick " + std::to_string(last_tick_) +
                        " (" + std::to_string(last_count_) + ")");
  last_tick_ = tick;
  last_count_ = published;
  marks_[tick] = published;
  // a reader is never more than a tick or two behind its writer: keep the newest few marks
  while (marks_.size() > 16) marks_.erase(marks_.begin());
}

std::optional<uint64_t> TopicTickGate::missing(int64_t tick) const {
  auto it = marks_.find(tick);
  if (it == marks_.end()) {
    if (tick < last_tick_ && !marks_.empty() && tick < marks_.begin()->first && taken_ >= last_count_) return 0;
    return std::nullopt;
  }
  return it->second > taken_ ? it->second - taken_ : 0;
}

bool TopicTickGate::complete(int64_t tick) const {
  const auto m = missing(tick);
  return m && *m == 0;
}

int64_t tickCount(double duration, double dt) {
  if (!(dt > 0) || !(duration >= 0)) throw ProtocolError("tickCount: need duration >= 0 and dt > 0");
  return static_cast<int64_t>(std::llround(duration / dt));
}

}  // namespace scv::dds
