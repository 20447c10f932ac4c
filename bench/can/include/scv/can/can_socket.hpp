#pragma once
// The link to the bus, behind an interface so that the gateway link's error handling can be tested
// on a host without CAN (FakeCanSocket in the tests) and run for real on SocketCAN (vcan in the qemu
// guest, a real interface on a rig).
#include <cerrno>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "scv/can/frame.hpp"

namespace scv::can {

// What the kernel tells about a received frame (recvmsg control messages).
struct RxInfo {
  // Receive time stamp, CLOCK_REALTIME (as candump prints): the interface's hardware stamp when it
  // has one (SO_TIMESTAMPING, RAW_HARDWARE), else the kernel's software stamp taken when the frame
  // entered the network stack (SO_TIMESTAMPNS). has_stamp false: none came (a fake socket).
  bool has_stamp = false;
  bool hardware = false;
  int64_t sec = 0, nsec = 0;
  // SO_RXQ_OVFL: frames the kernel dropped on this socket (receive queue full) since it was opened,
  // cumulative. has_drops false: no counter came with the frame.
  bool has_drops = false;
  uint32_t drops = 0;
};

// SO_RXQ_OVFL is the open socket's running total: what a reader lost is the difference to the
// total it saw last. One per socket; reset() when the socket is reopened (a new one counts from 0).
class RxDropCounter {
 public:
  // The frames the kernel dropped before this receive (receive()'s error code and info), 0 if none
  // or if no counter came with it.
  uint32_t lostBefore(int err, const RxInfo& info) {
    if ((err != 0 && err != EBADMSG) || !info.has_drops || info.drops == last_) return 0;
    const uint32_t lost = info.drops - last_;
    last_ = info.drops;
    return lost;
  }
  void reset() { last_ = 0; }

 private:
  uint32_t last_ = 0;
};

// Socket set-up applied at every open() (set before open).
struct CanSocketOptions {
  // CAN_RAW_FILTER: (id, mask) pairs in SocketCAN's form (id and mask include CAN_EFF_FLAG /
  // CAN_RTR_FLAG bits); only matching frames are queued on the socket. Empty: every frame.
  std::vector<std::pair<uint32_t, uint32_t>> filters;
  bool error_frames = false;  // CAN_RAW_ERR_FILTER = CAN_ERR_MASK: the controller's error frames too
  bool fd = false;            // CAN_RAW_FD_FRAMES: send and receive CAN FD frames (CANFD_MTU)
};

// The SocketCAN filter pair that matches exactly one id (data and RTR frames of it).
std::pair<uint32_t, uint32_t> exactIdFilter(uint32_t id, bool extended);

class CanSocket {
 public:
  virtual ~CanSocket() = default;
  void setOptions(const CanSocketOptions& o) { options_ = o; }
  const CanSocketOptions& options() const { return options_; }
  // Binds to the interface. Returns 0, or an errno: ENODEV (no such interface), ENETDOWN (exists
  // but is down), EAFNOSUPPORT (kernel without CAN), or another errno of socket/bind.
  virtual int open(const std::string& iface) = 0;
  virtual void close() = 0;
  virtual bool isOpen() const = 0;
  // Non-blocking. Returns 0 (queued), or an errno: ENOBUFS (qdisc full) / EAGAIN (socket buffer
  // full), ENETDOWN, ENODEV, ENXIO, ...
  virtual int send(const CanFrame& frame) = 0;
  // Waits at most timeout_ms (0: just looks). Returns 0 (frame filled; with `info`, its time stamp
  // and the socket's drop counter), EAGAIN (nothing), EBADMSG (a frame of unexpected size/type was
  // read and dropped), or an errno (ENETDOWN, ENODEV, ...). Error frames come as frame.error.
  virtual int receive(CanFrame& frame, int timeout_ms, RxInfo* info = nullptr) = 0;

 protected:
  CanSocketOptions options_;
};

// Raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW), non-blocking, bound to one interface, with kernel
// receive time stamps (SO_TIMESTAMPNS, and SO_TIMESTAMPING hardware stamps where the interface has
// them), the receive-queue drop counter (SO_RXQ_OVFL) and the options' filters / FD mode.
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
