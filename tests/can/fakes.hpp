#pragma once
// Test doubles for the CAN link: a fake clock (time moves only when told, or when the code under
// test sleeps/waits) and a scripted socket (open/send results, frames to receive); and the message
// a can: section is refused with.
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <deque>
#include <string>
#include <vector>

#include "scv/can/can_socket.hpp"
#include "scv/can/gateway_link.hpp"

namespace scv::can::test {

class FakeClock : public Clock {
 public:
  double t = 100.0;
  std::vector<double> sleeps_until;  // every sleepUntil target, in order
  double now() const override { return t; }
  void sleepUntil(double target) override {
    sleeps_until.push_back(target);
    if (target > t) t = target;
  }
};

struct FakeBus {
  // Scripted results; when a queue is empty the default (0 = success) applies.
  std::deque<int> open_results;
  std::deque<int> send_results;
  std::deque<std::pair<int, CanFrame>> rx;  // (errno or 0, frame)
  std::deque<RxInfo> rx_info;               // the kernel's stamp / drop counter of each rx frame (optional)
  std::vector<CanSocketOptions> options;    // the options of every open()
  std::vector<CanFrame> sent;
  std::vector<std::string> opened;  // interface names passed to open()
  int open_calls = 0, send_calls = 0;
  FakeClock* clock = nullptr;  // receive(timeout) advances it when nothing is queued
};

class FakeCanSocket : public CanSocket {
 public:
  explicit FakeCanSocket(FakeBus& bus) : bus_(bus) {}
  int open(const std::string& iface) override {
    ++bus_.open_calls;
    bus_.opened.push_back(iface);
    bus_.options.push_back(options_);
    int r = 0;
    if (!bus_.open_results.empty()) {
      r = bus_.open_results.front();
      bus_.open_results.pop_front();
    }
    open_ = r == 0;
    return r;
  }
  void close() override { open_ = false; }
  bool isOpen() const override { return open_; }
  int send(const CanFrame& f) override {
    ++bus_.send_calls;
    int r = 0;
    if (!bus_.send_results.empty()) {
      r = bus_.send_results.front();
      bus_.send_results.pop_front();
    }
    if (r == 0) bus_.sent.push_back(f);
    return r;
  }
  int receive(CanFrame& f, int timeout_ms, RxInfo* info = nullptr) override {
    if (bus_.rx.empty()) {
      if (bus_.clock && timeout_ms > 0) bus_.clock->t += timeout_ms * 1e-3;
      return EAGAIN;
    }
    auto [err, frame] = bus_.rx.front();
    bus_.rx.pop_front();
    if (err == 0) f = frame;
    if (!bus_.rx_info.empty()) {
      if (info) *info = bus_.rx_info.front();
      bus_.rx_info.pop_front();
    } else if (info) {
      *info = RxInfo{};
    }
    return err;
  }

 private:
  FakeBus& bus_;
  bool open_ = false;
};

// parseCanLinkConfig's CanConfigError for the document `yaml` (its can: section, file "s.yaml",
// repository "/repo"); "" if it is accepted.
inline std::string canConfigError(const std::string& yaml) {
  try {
    parseCanLinkConfig(YAML::Load(yaml)["can"], "s.yaml", "/repo");
  } catch (const CanConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace scv::can::test
