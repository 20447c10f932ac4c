#include "scv/dds/process_group.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <thread>

namespace scv::dds {

namespace {
// Closes descriptors lo..hi (async-signal-safe: used between fork and exec).
void closeRange(unsigned lo, unsigned hi) {
  if (lo > hi) return;
  if (::syscall(SYS_close_range, lo, hi, 0) == 0) return;
  // kernels before 5.9: one by one, up to the descriptor limit
  struct rlimit rl {};
  unsigned top = (::getrlimit(RLIMIT_NOFILE, &rl) == 0 && rl.rlim_cur != RLIM_INFINITY)
                     ? static_cast<unsigned>(rl.rlim_cur) - 1
                     : 65535u;
  if (hi < top) top = hi;
  for (unsigned fd = lo; fd <= top; ++fd) ::close(static_cast<int>(fd));
}
}  // namespace

std::string ChildExit::describe() const {
  const std::string on = host.empty() ? "" : " on host " + host;
  if (!host.empty() && exited && code == kSshFailure) return "lost its ssh connection to host " + host + " (exit 255)";
  if (exited) return "exited with code " + std::to_string(code) + on;
  return "killed by signal " + std::to_string(signal) + " (" + strsignal(signal) + ")" + on;
}

ProcessGroup::~ProcessGroup() {
  {
    std::lock_guard lk(mutex_);
    stopping_ = true;
  }
  stop_cv_.notify_all();
  if (heartbeat_.joinable()) heartbeat_.join();
  if (pgid_ > 0) ::kill(-pgid_, SIGKILL);
  for (auto& c : children_) {
    if (c.alive) reap(c, 0);
    if (c.control >= 0) ::close(c.control);
  }
}

pid_t ProcessGroup::spawn(const std::string& name, const std::vector<std::string>& argv, const std::string& log_path) {
  const pid_t pid = start(argv, log_path, -1);
  std::lock_guard lk(mutex_);
  children_.push_back({name, pid, true, "", -1});
  return pid;
}

pid_t ProcessGroup::spawnRemote(const std::string& name, const std::string& host,
                                const std::vector<std::string>& launcher, const std::vector<std::string>& argv,
                                const std::string& log_path) {
  int sv[2];
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
    throw std::runtime_error(std::string("socketpair: ") + std::strerror(errno));
  std::vector<std::string> full = launcher;
  full.insert(full.end(), argv.begin(), argv.end());
  pid_t pid;
  try {
    pid = start(full, log_path, sv[1]);
  } catch (...) {
    ::close(sv[0]);
    ::close(sv[1]);
    throw;
  }
  ::close(sv[1]);
  ::fcntl(sv[0], F_SETFL, O_NONBLOCK);  // a stalled ssh must not stall the supervisor
  std::lock_guard lk(mutex_);
  children_.push_back({name, pid, true, host, sv[0]});
  sendLine(children_.back(), kAliveLine);
  if (!heartbeat_.joinable()) heartbeat_ = std::thread([this] { heartbeat(); });
  return pid;
}

void ProcessGroup::sendLine(const Child& c, const std::string& line) {
  const std::string l = line + "\n";
  // MSG_NOSIGNAL: an ssh that has gone away is reaped by poll(), not a SIGPIPE here; a full
  // buffer (the host cut off) drops the line: remote-exec times out on the missing heartbeats.
  (void)::send(c.control, l.data(), l.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
}

void ProcessGroup::heartbeat() {
  std::unique_lock lk(mutex_);
  while (!stopping_) {
    for (const auto& c : children_)
      if (c.alive && c.control >= 0) sendLine(c, kAliveLine);
    stop_cv_.wait_for(lk, kAlivePeriod, [this] { return stopping_; });
  }
}

pid_t ProcessGroup::start(const std::vector<std::string>& argv, const std::string& log_path, int stdin_fd) {
  if (argv.empty()) throw std::invalid_argument("spawn: empty argv");
  if (::access(argv[0].c_str(), X_OK) != 0)
    throw std::runtime_error("cannot execute " + argv[0] + ": " + std::strerror(errno));
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  int log_fd = -1;
  if (!log_path.empty()) {
    log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd < 0) throw std::runtime_error("cannot open " + log_path + ": " + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  const pid_t group = pgid_;
  std::vector<int> keep = inherited_;  // sorted here: the child may not allocate
  std::sort(keep.begin(), keep.end());
  pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    // Child: only async-signal-safe calls until exec.
    ::setpgid(0, group);  // group 0: become the leader of a new group
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(127);  // the supervisor died before prctl took effect
    // The supervisor blocks/handles SIGINT and SIGTERM; the child starts from defaults.
    sigset_t none;
    sigemptyset(&none);
    ::sigprocmask(SIG_SETMASK, &none, nullptr);
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    if (log_fd >= 0) {
      ::dup2(log_fd, STDOUT_FILENO);
      ::dup2(log_fd, STDERR_FILENO);
    }
    if (stdin_fd >= 0) ::dup2(stdin_fd, STDIN_FILENO);
    // Nothing else of the supervisor's: descriptors opened without O_CLOEXEC by libraries (Fast
    // DDS's sockets) would otherwise live on in every service.
    unsigned next = 3;
    for (int fd : keep) {
      if (fd < static_cast<int>(next)) continue;
      closeRange(next, static_cast<unsigned>(fd) - 1);
      ::fcntl(fd, F_SETFD, 0);  // passed on purpose: survives the exec
      next = static_cast<unsigned>(fd) + 1;
    }
    closeRange(next, ~0u);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  // Parent: set the group too (whichever of parent/child runs first wins the race harmlessly).
  ::setpgid(pid, group == 0 ? pid : group);
  if (pgid_ == 0) pgid_ = pid;
  if (log_fd >= 0) ::close(log_fd);
  return pid;
}

std::optional<ChildExit> ProcessGroup::reap(Child& c, int options) {
  int status = 0;
  pid_t r;
  do {
    r = ::waitpid(c.pid, &status, options);
  } while (r < 0 && errno == EINTR);
  if (r != c.pid) return std::nullopt;
  {
    std::lock_guard lk(mutex_);
    c.alive = false;
  }
  ChildExit e;
  e.name = c.name;
  e.host = c.host;
  e.pid = c.pid;
  if (WIFEXITED(status)) {
    e.exited = true;
    e.code = WEXITSTATUS(status);
    if (!c.host.empty() && e.code > 128 && e.code < kSshFailure) {  // remote-exec: 128 + the service's signal
      e.exited = false;
      e.signal = e.code - 128;
      e.code = 0;
    }
  } else if (WIFSIGNALED(status)) {
    e.signal = WTERMSIG(status);
  }
  return e;
}

std::vector<ChildExit> ProcessGroup::poll() {
  std::vector<ChildExit> out;
  for (auto& c : children_)
    if (c.alive)
      if (auto e = reap(c, WNOHANG)) out.push_back(*e);
  return out;
}

std::vector<ChildExit> ProcessGroup::stop(std::chrono::milliseconds grace) {
  std::vector<ChildExit> out;
  for (auto& c : children_)
    if (c.alive) signal(c.name, SIGTERM);
  auto deadline = std::chrono::steady_clock::now() + grace;
  while (std::chrono::steady_clock::now() < deadline) {
    auto ended = poll();
    out.insert(out.end(), ended.begin(), ended.end());
    if (running().empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  if (pgid_ > 0) ::kill(-pgid_, SIGKILL);  // stragglers, and anything they may have started
  for (auto& c : children_)
    if (c.alive)
      if (auto e = reap(c, 0)) out.push_back(*e);
  return out;
}

void ProcessGroup::signal(const std::string& name, int sig) {
  std::lock_guard lk(mutex_);
  for (auto& c : children_) {
    if (!c.alive || c.name != name) continue;
    if (c.control >= 0)
      sendLine(c, "signal " + std::to_string(sig));
    else
      ::kill(c.pid, sig);
  }
}

std::optional<pid_t> ProcessGroup::pidOf(const std::string& name) const {
  for (const auto& c : children_)
    if (c.name == name) return c.pid;
  return std::nullopt;
}

std::vector<std::string> ProcessGroup::running() const {
  std::vector<std::string> r;
  for (const auto& c : children_)
    if (c.alive) r.push_back(c.name);
  return r;
}

}  // namespace scv::dds
