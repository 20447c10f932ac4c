#pragma once
// The bench's child processes: started in one process group of their own, each with
// PR_SET_PDEATHSIG = SIGKILL so that none outlives the supervisor (not even when the supervisor
// itself is killed with SIGKILL). stop() ends them politely (SIGTERM), then SIGKILLs the group.
// A child inherits no descriptor but stdin, its log as stdout/stderr, and those given to
// inheritFd(): every other one above 2 is closed before exec, whoever opened it and whether or not
// it is close-on-exec (the supervisor's recorder files, Fast DDS's sockets).
#include <sys/types.h>

#include <chrono>
#include <condition_variable>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace scv::dds {

struct ChildExit {
  std::string name;
  std::string host;  // a remote child's host (spawnRemote); empty: this host
  pid_t pid = -1;
  bool exited = false;  // normal exit (then `code`), else killed by `signal`
  int code = 0;
  int signal = 0;
  bool ok() const { return exited && code == 0; }
  std::string describe() const;  // "exited with code 3" / "killed by signal 9 (Killed)" [" on host h2"]
};

// The protocol between the group and a remote child's `scvbench remote-exec` (docs/deploy.md):
// lines on its stdin. kAliveLine every kAlivePeriod; "signal N" asks it to send signal N to the
// service. No line for kAliveTimeout, or the end of stdin (the supervisor, its ssh or its host is
// gone), and remote-exec SIGKILLs the service: no service outlives its supervisor on any host.
inline constexpr const char* kAliveLine = "alive";
inline constexpr std::chrono::milliseconds kAlivePeriod{250};
inline constexpr std::chrono::milliseconds kAliveTimeout{2000};
// remote-exec's exit status for a service killed by signal N is 128 + N (as a shell's); ssh's own
// failure (connection refused, lost) is 255.
inline constexpr int kSshFailure = 255;

class ProcessGroup {
 public:
  ProcessGroup() = default;
  ~ProcessGroup();  // kills whatever is still running (SIGKILL) and reaps it
  ProcessGroup(const ProcessGroup&) = delete;
  ProcessGroup& operator=(const ProcessGroup&) = delete;

  // Starts argv[0] (a path) with its stdout/stderr written to log_path (truncated; if not empty).
  // Throws std::runtime_error if it cannot be started (e.g. the binary does not exist).
  pid_t spawn(const std::string& name, const std::vector<std::string>& argv, const std::string& log_path = "");
  // A child on `host`: `launcher` (ssh ... HOST -- BIN/scvbench remote-exec --) followed by argv,
  // started as spawn() does with its stdin a socket this group writes the protocol above to
  // (a heartbeat thread). Its exit status is the remote service's (128 + N: killed by signal N).
  pid_t spawnRemote(const std::string& name, const std::string& host, const std::vector<std::string>& launcher,
                    const std::vector<std::string>& argv, const std::string& log_path = "");

  // `fd` is passed to every child started from now on, open under the same number (its
  // close-on-exec flag cleared in the child only). The caller keeps it open.
  void inheritFd(int fd) { inherited_.push_back(fd); }

  // Reaps children that ended since the last call (non-blocking).
  std::vector<ChildExit> poll();
  // Sends SIGTERM to every running child, waits up to `grace` for them to end, then SIGKILLs the
  // group. Returns how every child that was still running ended.
  std::vector<ChildExit> stop(std::chrono::milliseconds grace);
  // Kills one child by signal (tests, fault drills); a remote one through its remote-exec.
  void signal(const std::string& name, int sig);

  pid_t pgid() const { return pgid_; }
  std::optional<pid_t> pidOf(const std::string& name) const;
  std::vector<std::string> running() const;

 private:
  struct Child {
    std::string name;
    pid_t pid;
    bool alive;
    std::string host;  // remote: its host
    int control = -1;  // remote: the group's end of its stdin socket
  };
  // fork + exec as described above; stdin_fd >= 0 becomes the child's stdin. The caller records it.
  pid_t start(const std::vector<std::string>& argv, const std::string& log_path, int stdin_fd);
  std::optional<ChildExit> reap(Child& c, int options);
  void sendLine(const Child& c, const std::string& line);  // with mutex_ held
  void heartbeat();
  pid_t pgid_ = 0;
  std::vector<Child> children_;
  std::vector<int> inherited_;
  std::mutex mutex_;  // children_'s control sockets, shared with the heartbeat thread
  std::condition_variable stop_cv_;
  bool stopping_ = false;
  std::thread heartbeat_;
};

}  // namespace scv::dds
