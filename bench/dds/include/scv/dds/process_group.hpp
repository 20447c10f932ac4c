#pragma once
// The bench's child processes: started in one process group of their own, each with
// PR_SET_PDEATHSIG = SIGKILL so that none outlives the supervisor (not even when the supervisor
// itself is killed with SIGKILL). stop() ends them politely (SIGTERM), then SIGKILLs the group.
// A child inherits no descriptor but stdin, its log as stdout/stderr, and those given to
// inheritFd(): every other one above 2 is closed before exec, whoever opened it and whether or not
// it is close-on-exec (the supervisor's recorder files, Fast DDS's sockets).
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace scv::dds {

struct ChildExit {
  std::string name;
  pid_t pid = -1;
  bool exited = false;  // normal exit (then `code`), else killed by `signal`
  int code = 0;
  int signal = 0;
  bool ok() const { return exited && code == 0; }
  std::string describe() const;  // "exited with code 3" / "killed by signal 9 (Killed)"
};

class ProcessGroup {
 public:
  ProcessGroup() = default;
  ~ProcessGroup();  // kills whatever is still running (SIGKILL) and reaps it
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // Starts argv[0] (a path) with its stdout/stderr written to log_path (truncated; if not empty).
  // Throws std::runtime_error if it cannot be started (e.g. the binary does not exist).
  pid_t spawn(const std::string& name, const std::vector<std::string>& argv, const std::string& log_path = "");

  // `fd` is passed to every child started from now on, open under the same number (its
  // close-on-exec flag cleared in the child only). The caller keeps it open.
  void inheritFd(int fd) { inherited_.push_back(fd); }

  // Reaps children that ended since the last call (non-blocking).
  std::vector<ChildExit> poll();
  // Sends SIGTERM to every running child, waits up to `grace` for them to end, then SIGKILLs the
  // group. Returns how every child that was still running ended.
  std::vector<ChildExit> stop(std::chrono::milliseconds grace);
  // Kills one child by signal (tests, fault drills).
  void signal(const std::string& name, int sig);

  pid_t pgid() const { return pgid_; }
  std::optional<pid_t> pidOf(const std::string& name) const;
  std::vector<std::string> running() const;

 private:
  struct Child {
    std::string name;
    pid_t pid;
    bool alive;
  };
  std::optional<ChildExit> reap(Child& c, int options);
  pid_t pgid_ = 0;
  std::vector<Child> children_;
  std::vector<int> inherited_;
};

}  // namespace scv::dds
