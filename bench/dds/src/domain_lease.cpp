#include "scv/dds/domain_lease.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace scv::dds {

std::optional<DomainLease> DomainLease::tryLock(int id, const std::string& lock_dir) {
  std::string path = lock_dir + "/scvbench-domain-" + std::to_string(id) + ".lock";
  int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
  if (fd < 0) throw std::runtime_error("cannot open " + path + ": " + std::strerror(errno));
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return std::nullopt;
  }
  // Informative only: which process holds the id.
  std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd, 0) == 0) (void)!::write(fd, pid.data(), pid.size());
  return DomainLease(id, fd);
}

DomainLease DomainLease::acquire(std::optional<int> requested, const std::string& lock_dir) {
  if (requested) {
    if (*requested < 0 || *requested > kMaxDomain)
      throw std::invalid_argument("--domain must be in 0.." + std::to_string(kMaxDomain) + ", got " +
                                  std::to_string(*requested));
    if (auto l = tryLock(*requested, lock_dir)) return std::move(*l);
    throw DomainBusy("DDS domain " + std::to_string(*requested) + " is in use by another scvbench run");
  }
  for (int id = kAutoFirst; id <= kAutoLast; ++id)
    if (auto l = tryLock(id, lock_dir)) return std::move(*l);
  throw DomainBusy("no free DDS domain in " + std::to_string(kAutoFirst) + ".." + std::to_string(kAutoLast));
}

DomainLease::DomainLease(DomainLease&& o) noexcept : id_(o.id_), fd_(o.fd_) { o.fd_ = -1; }
DomainLease& DomainLease::operator=(DomainLease&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    id_ = o.id_;
    fd_ = o.fd_;
    o.fd_ = -1;
  }
  return *this;
}
DomainLease::~DomainLease() {
  if (fd_ >= 0) ::close(fd_);  // closing the last descriptor releases the flock
}

}  // namespace scv::dds
