#pragma once
// The link to the bus, behind an interface so that the gateway link's error handling can be tested
// on a host without CAN (FakeCanSocket in the tests) and run for real on SocketCAN (vcan in the qemu
// guest, a real interface on a rig).
#include <memory>
#include <string>

#include "scv/can/frame.hpp"

namespace scv::can {

class CanSocket {
 public:
  virtual ~CanSocket() = default;
  // Binds to the interface. Returns 0, or an errno: ENODEV (no such interface), ENETDOWN (exists
  // but is down), EAFNOSUPPORT (kernel without CAN), or another errno of socket/bind.
  virtual int open(const std::string& iface) = 0;
  virtual void close() = 0;
  virtual bool isOpen() const = 0;
  // Non-blocking. Returns 0 (queued), or an errno: ENOBUFS (qdisc full) / EAGAIN (socket buffer
  // full), ENETDOWN, ENODEV, ENXIO, ...
  virtual int send(const CanFrame& frame) = 0;
  // Waits at most timeout_ms (0: just looks). Returns 0 (frame filled), EAGAIN (nothing), EBADMSG
  // (a frame of unexpected size/type was read and dropped), or an errno (ENETDOWN, ENODEV, ...).
  virtual int receive(CanFrame& frame, int timeout_ms) = 0;
};

// Raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW), non-blocking, bound to one interface. No kernel
// filter is installed: foreign frames must reach the link so that they are counted.
std::unique_ptr<CanSocket> makeSocketCanSocket();

// Monotonic time and sleeping, injectable so that retry, reopen and replay timing are testable with
// a fake clock.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual double now() const = 0;         // s, monotonic
  virtual void sleepUntil(double t) = 0;  // absolute, monotonic
  void sleepFor(double dt) { sleepUntil(now() + dt); }
};
// CLOCK_MONOTONIC with clock_nanosleep(TIMER_ABSTIME).
Clock& systemClock();

}  // namespace scv::can
