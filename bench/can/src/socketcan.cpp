// SocketCAN raw socket and the system clock. Built against linux-libc-dev's headers, which exist
// even where the running kernel has no CAN (then socket() fails with EAFNOSUPPORT, reported).
#include <errno.h>
#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <linux/errqueue.h>
#include <linux/net_tstamp.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "scv/can/can_socket.hpp"
#include "scv/can/socketcan_detail.hpp"

namespace scv::can {

std::pair<uint32_t, uint32_t> exactIdFilter(uint32_t id, bool extended) {
  if (extended) return {(id & CAN_EFF_MASK) | CAN_EFF_FLAG, CAN_EFF_MASK | CAN_EFF_FLAG};
  return {id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG};
}

void parseRxControl(msghdr& msg, RxInfo& info) {
  info = RxInfo{};
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level != SOL_SOCKET) continue;
    if (c->cmsg_type == SO_TIMESTAMPNS && c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      if (!info.hardware) {
        info.has_stamp = true;
        info.sec = ts.tv_sec;
        info.nsec = ts.tv_nsec;
      }
    } else if (c->cmsg_type == SO_TIMESTAMPING && c->cmsg_len >= CMSG_LEN(sizeof(scm_timestamping))) {
      scm_timestamping st{};
      std::memcpy(&st, CMSG_DATA(c), sizeof st);
      if (st.ts[2].tv_sec != 0 || st.ts[2].tv_nsec != 0) {  // ts[2]: raw hardware stamp
        info.has_stamp = info.hardware = true;
        info.sec = st.ts[2].tv_sec;
        info.nsec = st.ts[2].tv_nsec;
      } else if (!info.has_stamp && (st.ts[0].tv_sec != 0 || st.ts[0].tv_nsec != 0)) {
        info.has_stamp = true;
        info.sec = st.ts[0].tv_sec;
        info.nsec = st.ts[0].tv_nsec;
      }
    } else if (c->cmsg_type == SO_RXQ_OVFL && c->cmsg_len >= CMSG_LEN(sizeof(uint32_t))) {
      std::memcpy(&info.drops, CMSG_DATA(c), sizeof(uint32_t));
      info.has_drops = true;
    }
  }
}

namespace {

// setsockopt that only a kernel without the option refuses; its failure is not fatal (the frame
// is still received, without the stamp or counter).
void trySet(int fd, int level, int name, const void* v, socklen_t n) { (void)::setsockopt(fd, level, name, v, n); }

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
    const int on = 1;
    trySet(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
    const int ts_flags = SOF_TIMESTAMPING_RX_HARDWARE | SOF_TIMESTAMPING_RAW_HARDWARE;
    trySet(fd, SOL_SOCKET, SO_TIMESTAMPING, &ts_flags, sizeof ts_flags);
    trySet(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on);
    if (int e = applyOptions(fd); e != 0) {
      ::close(fd);
      return e;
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
    const canid_t id = f.error ? (f.id & CAN_ERR_MASK) | CAN_ERR_FLAG
                               : f.id | (f.extended ? CAN_EFF_FLAG : 0U) | (f.rtr && !f.fd ? CAN_RTR_FLAG : 0U);
    ssize_t n = 0, want = 0;
    if (f.fd) {
      canfd_frame cf{};
      cf.can_id = id;
      cf.len = std::min<uint8_t>(f.dlc, CANFD_MAX_DLEN);
      cf.flags = f.fd_flags & (CANFD_BRS | CANFD_ESI);
      std::memcpy(cf.data, f.data.data(), cf.len);
      want = CANFD_MTU;
      n = ::write(fd_, &cf, CANFD_MTU);
    } else {
      can_frame cf{};
      cf.can_id = id;
      cf.len = std::min<uint8_t>(f.dlc, CAN_MAX_DLEN);
      if (cf.len == CAN_MAX_DLEN && f.len8_dlc > CAN_MAX_DLEN && f.len8_dlc <= CAN_MAX_RAW_DLC)
        cf.len8_dlc = f.len8_dlc;
      std::memcpy(cf.data, f.data.data(), cf.len);
      want = CAN_MTU;
      n = ::write(fd_, &cf, CAN_MTU);
    }
    if (n == want) return 0;
    if (n < 0) return errno == EWOULDBLOCK ? EAGAIN : errno;
    return EIO;
  }

  int receive(CanFrame& f, int timeout_ms, RxInfo* info = nullptr) override {
    if (fd_ < 0) return EBADF;
    if (timeout_ms > 0) {
      pollfd p{fd_, POLLIN, 0};
      const int r = ::poll(&p, 1, timeout_ms);
      if (r == 0) return EAGAIN;
      if (r < 0) return errno == EINTR ? EAGAIN : errno;
    }
    canfd_frame cf{};
    iovec iov{&cf, sizeof cf};
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timespec)) + CMSG_SPACE(sizeof(scm_timestamping)) +
                                  CMSG_SPACE(sizeof(uint32_t)) + 64];
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, 0);
    if (n < 0) return errno == EWOULDBLOCK ? EAGAIN : errno;
    RxInfo rx;
    parseRxControl(msg, rx);
    if (info) *info = rx;
    const bool fd_frame = n == static_cast<ssize_t>(CANFD_MTU);
    if (!fd_frame && n != static_cast<ssize_t>(CAN_MTU)) return EBADMSG;
    if (cf.len > (fd_frame ? CANFD_MAX_DLEN : CAN_MAX_DLEN)) return EBADMSG;
    f = CanFrame{};
    f.fd = fd_frame;
    f.error = (cf.can_id & CAN_ERR_FLAG) != 0;
    if (f.error) {
      f.id = cf.can_id & CAN_ERR_MASK;
    } else {
      f.extended = (cf.can_id & CAN_EFF_FLAG) != 0;
      f.rtr = !fd_frame && (cf.can_id & CAN_RTR_FLAG) != 0;
      f.id = cf.can_id & (f.extended ? CAN_EFF_MASK : CAN_SFF_MASK);
    }
    f.dlc = cf.len;
    if (fd_frame) {
      f.fd_flags = cf.flags;
    } else {
      const auto* cc = reinterpret_cast<const can_frame*>(&cf);
      if (cc->len == CAN_MAX_DLEN && cc->len8_dlc > CAN_MAX_DLEN && cc->len8_dlc <= CAN_MAX_RAW_DLC)
        f.len8_dlc = cc->len8_dlc;
    }
    std::memcpy(f.data.data(), cf.data, cf.len);
    return 0;
  }

 private:
  int applyOptions(int fd) {
    const CanSocketOptions& o = options_;
    if (!o.filters.empty()) {
      std::vector<can_filter> f;
      for (const auto& [id, mask] : o.filters) f.push_back(can_filter{id, mask});
      if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(),
                       static_cast<socklen_t>(f.size() * sizeof(can_filter))) < 0)
        return errno;
    }
    if (o.error_frames) {
      const can_err_mask_t mask = CAN_ERR_MASK;
      if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0) return errno;
    }
    if (o.fd) {
      const int on = 1;
      if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) < 0) return errno;
    }
    return 0;
  }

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
