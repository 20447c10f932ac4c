#pragma once
// A DDS domain id held for the lifetime of one run, so that parallel runs never share a domain.
// Each id is claimed by an exclusive flock() on <lock_dir>/scvbench-domain-<id>.lock; the kernel
// releases the lock when the holder exits, even on SIGKILL, so stale files never block an id.
// The lock belongs to the open file description, not to a process: a run passes fd() to its
// services (ProcessGroup::inheritFd), so the id stays taken until the last process of the run is
// gone, even when the supervisor is killed first and its services take a moment to die.
#include <optional>
#include <stdexcept>
#include <string>

namespace scv::dds {

class DomainBusy : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class DomainLease {
 public:
  // Ids tried when none is requested. Tests pass explicit ids >= 100 (see docs/architecture.md).
  static constexpr int kAutoFirst = 1;
  static constexpr int kAutoLast = 99;
  static constexpr int kMaxDomain = 232;  // Fast DDS's port formula overflows 16 bits above this

  // requested: that id or DomainBusy (std::invalid_argument if out of 0..232); nullopt: the first
  // free id of kAutoFirst..kAutoLast (DomainBusy if none).
  static DomainLease acquire(std::optional<int> requested, const std::string& lock_dir = "/tmp");

  DomainLease(DomainLease&& o) noexcept;
  DomainLease& operator=(DomainLease&& o) noexcept;
  DomainLease(const DomainLease&) = delete;
  DomainLease& operator=(const DomainLease&) = delete;
  ~DomainLease();
  int id() const { return id_; }
  int fd() const { return fd_; }  // the locked descriptor (close-on-exec)

 private:
  DomainLease(int id, int fd) : id_(id), fd_(fd) {}
  static std::optional<DomainLease> tryLock(int id, const std::string& lock_dir);
  int id_ = -1;
  int fd_ = -1;
};

}  // namespace scv::dds
