// SocketCAN raw socket and the system clock. Built against linux-libc-dev's headers, which exist
// even where the running kernel has no CAN (then socket() fails with EAFNOSUPPORT, reported).
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstring>

#include "scv/can/can_socket.hpp"

namespace scv::can {

namespace {

class SocketCanSocket final : public CanSocket {
 public:
  ~SocketCanSocket() override { close(); }

  int open(const std::string& iface) override {
    close();
    if (iface.empty() || iface.size() >= IFNAMSIZ) return EINVAL;
    int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    if (fd < 0) return errno;
    ifreq ifr{};
    std::strncpy(ifr.ifr_name, iface.c_str(), IFNAMSIZ - 1);
    if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
      const int e = errno;
      ::close(fd);
      return e == ENODEV ? ENODEV : e;
    }
    const int ifindex = ifr.ifr_ifindex;
    if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) {
      const int e = errno;
      ::close(fd);
      return e;
    }
    if (!(ifr.ifr_flags & IFF_UP)) {
      ::close(fd);
      return ENETDOWN;
    }
    sockaddr_can addr{};
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) {
      const int e = errno;
      ::close(fd);
      return e;
    }
    fd_ = fd;
    return 0;
  }

  void close() override {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

  bool isOpen() const override { return fd_ >= 0; }

  int send(const CanFrame& f) override {
    if (fd_ < 0) return EBADF;
    can_frame cf{};
    cf.can_id = f.id | (f.extended ? CAN_EFF_FLAG : 0U) | (f.rtr ? CAN_RTR_FLAG : 0U);
    cf.can_dlc = f.dlc;
    std::memcpy(cf.data, f.data.data(), 8);
    const ssize_t n = ::write(fd_, &cf, sizeof cf);
    if (n == static_cast<ssize_t>(sizeof cf)) return 0;
    if (n < 0) return errno == EWOULDBLOCK ? EAGAIN : errno;
    return EIO;
  }

  int receive(CanFrame& f, int timeout_ms) override {
    if (fd_ < 0) return EBADF;
    if (timeout_ms > 0) {
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, timeout_ms);
      if (r == 0) return EAGAIN;
      if (r < 0) return errno == EINTR ? EAGAIN : errno;
    }
    can_frame cf{};
    const ssize_t n = ::read(fd_, &cf, sizeof cf);
    if (n < 0) return errno == EWOULDBLOCK ? EAGAIN : errno;
    if (n != static_cast<ssize_t>(sizeof cf) || cf.can_dlc > 8 || (cf.can_id & CAN_ERR_FLAG)) return EBADMSG;
    f.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
    f.rtr = (cf.can_id & CAN_RTR_FLAG) != 0;
    f.id = cf.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    f.dlc = cf.can_dlc;
    f.data.fill(0);
    std::memcpy(f.data.data(), cf.data, cf.can_dlc);
    return 0;
  }

 private:
  int fd_ = -1;
};

class SystemClock final : public Clock {
 public:
  double now() const override {
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
  }
  void sleepUntil(double t) override {
    if (!(t > now())) return;
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(std::floor(t));
    ts.tv_nsec = static_cast<long>((t - std::floor(t)) * 1e9);
    if (ts.tv_nsec >= 1000000000L) {
      ts.tv_sec += 1;
      ts.tv_nsec -= 1000000000L;
    }
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
    }
  }
};

}  // namespace

std::unique_ptr<CanSocket> makeSocketCanSocket() { return std::make_unique<SocketCanSocket>(); }

Clock& systemClock() {
  static SystemClock clock;
  return clock;
}

}  // namespace scv::can
