#include "scv/dds/remote_exec.hpp"

#include <fcntl.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ostream>
#include <stdexcept>

#include "scv/dds/process_group.hpp"

namespace scv::dds {
namespace {
volatile sig_atomic_t g_term_signal = 0;
extern "C" void onTerm(int sig) { g_term_signal = sig; }

int exitStatusOf(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return 1;
}
}  // namespace

int remoteExec(const RemoteExecOptions& o, std::ostream& err) {
  if (o.argv.empty()) throw std::invalid_argument("remote-exec: no program");
  // sshd gives no terminal: SIGHUP/SIGTERM/SIGINT to this process are forwarded as a stop.
  struct sigaction sa {};
  sa.sa_handler = onTerm;
  sigemptyset(&sa.sa_mask);
  for (int s : {SIGTERM, SIGINT, SIGHUP}) ::sigaction(s, &sa, nullptr);
  ::signal(SIGPIPE, SIG_IGN);
  if (o.realtime_priority > 0) {  // before the fork: the service inherits it
    sched_param sp{};
    sp.sched_priority = o.realtime_priority;
    if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
      err << "scvbench remote-exec: cannot switch to SCHED_FIFO " << o.realtime_priority << ": " << std::strerror(errno)
          << " (needs root, CAP_SYS_NICE or an rtprio limit on this host)\n"
          << std::flush;
      return 1;
    }
  }

  std::vector<char*> cargv;
  for (const auto& a : o.argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  if (pid == 0) {
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);  // remote-exec killed: the service too
    if (::getppid() != parent) ::_exit(127);
    ::signal(SIGPIPE, SIG_DFL);
    for (int s : {SIGTERM, SIGINT, SIGHUP}) ::signal(s, SIG_DFL);
    const int devnull = ::open("/dev/null", O_RDONLY);
    if (devnull >= 0) ::dup2(devnull, STDIN_FILENO);  // the protocol is remote-exec's, not the service's
    if (!o.chdir.empty() && ::chdir(o.chdir.c_str()) != 0) ::_exit(126);
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
  ::setpgid(pid, pid);

  auto killAll = [&](const std::string& why) {
    err << "scvbench remote-exec: " << why << ": SIGKILL to " << o.argv[0] << " (pid " << pid << ")\n" << std::flush;
    ::kill(-pid, SIGKILL);
  };
  std::string line;
  auto last_alive = std::chrono::steady_clock::now();
  bool killed = false;
  for (;;) {
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      ::kill(-pid, SIGKILL);  // anything the service left in its group
      return exitStatusOf(status);
    }
    if (g_term_signal && !killed) {
      ::kill(pid, g_term_signal == SIGHUP ? SIGTERM : g_term_signal);
      g_term_signal = 0;
    }
    pollfd p{STDIN_FILENO, POLLIN, 0};
    const int n = ::poll(&p, 1, 50);
    if (n > 0 && !killed) {
      char buf[256];
      const ssize_t got = ::read(STDIN_FILENO, buf, sizeof buf);
      if (got == 0 || (got < 0 && errno != EINTR && errno != EAGAIN)) {
        killAll("the supervisor's connection closed");
        killed = true;
        continue;
      }
      for (ssize_t i = 0; i < got; ++i) {
        if (buf[i] != '\n') {
          if (line.size() < 64) line += buf[i];
          continue;
        }
        if (line == kAliveLine) {
          last_alive = std::chrono::steady_clock::now();
        } else if (line.rfind("signal ", 0) == 0) {
          const int sig = std::atoi(line.c_str() + 7);
          if (sig > 0 && sig < 65) ::kill(pid, sig);
          last_alive = std::chrono::steady_clock::now();
        }
        line.clear();
      }
    }
    if (!killed && std::chrono::steady_clock::now() - last_alive > o.alive_timeout) {
      killAll("no word from the supervisor for " + std::to_string(o.alive_timeout.count()) + " ms");
      killed = true;
    }
  }
}

}  // namespace scv::dds
