#include "scv/dds/lockstep.hpp"

#include <algorithm>
#include <cmath>

namespace scv::dds {

TickBarrier::TickBarrier(std::vector<std::string> services) : services_(std::move(services)) {
  if (services_.empty()) throw ProtocolError("TickBarrier: no services");
}

void TickBarrier::begin(int64_t tick) {
  if (tick_ >= 0 && tick != tick_ + 1) throw ProtocolError("TickBarrier: tick " + std::to_string(tick) +
                                                           " does not follow " + std::to_string(tick_));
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

std::vector<std::string> TickBarrier::missing() const {
  std::vector<std::string> m;
  for (const auto& s : services_)
    if (!answered_.count(s)) m.push_back(s);
  return m;
}

int64_t tickCount(double duration, double dt) {
  if (!(dt > 0) || !(duration >= 0)) throw ProtocolError("tickCount: need duration >= 0 and dt > 0");
  return static_cast<int64_t>(std::llround(duration / dt));
}

}  // namespace scv::dds
