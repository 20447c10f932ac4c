#include "scv/supervisor/remote_hosts.hpp"

#include "scv/supervisor/security.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <thread>

namespace fs = std::filesystem;

namespace scv::supervisor {

namespace {
// ssh from PATH, as a path: ProcessGroup::spawn execs a path.
std::string sshProgram() {
  static const std::string path = [] {
    const char* env = std::getenv("PATH");
    std::string dirs = env && *env ? env : "/usr/bin:/bin";
    size_t start = 0;
    while (start <= dirs.size()) {
      const size_t end = std::min(dirs.find(':', start), dirs.size());
      const std::string cand = dirs.substr(start, end - start) + "/ssh";
      if (end > start && ::access(cand.c_str(), X_OK) == 0) return cand;
      start = end + 1;
    }
    return std::string("/usr/bin/ssh");
  }();
  return path;
}
}  // namespace

std::string shellQuote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

CommandResult runCommand(const std::vector<std::string>& argv, const std::string& stdin_path,
                         std::chrono::milliseconds timeout) {
  CommandResult res;
  int out[2];
  if (::pipe2(out, O_CLOEXEC) != 0) return res;
  const int in = ::open(stdin_path.empty() ? "/dev/null" : stdin_path.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) {
    res.output = "cannot open " + stdin_path + ": " + std::strerror(errno);
    ::close(out[0]);
    ::close(out[1]);
    return res;
  }
  std::vector<char*> cargv;
  for (const auto& a : argv) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    ::dup2(in, STDIN_FILENO);
    ::dup2(out[1], STDOUT_FILENO);
    ::dup2(out[1], STDERR_FILENO);
    ::execvp(cargv[0], cargv.data());
    ::_exit(127);
  }
  ::close(in);
  ::close(out[1]);
  if (pid < 0) {
    ::close(out[0]);
    return res;
  }
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  bool timed_out = false;
  for (;;) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{out[0], POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(std::min<long>(left.count(), 100))) <= 0) continue;
    char buf[4096];
    const ssize_t n = ::read(out[0], buf, sizeof buf);
    if (n <= 0) break;
    if (res.output.size() < 65536) res.output.append(buf, static_cast<size_t>(n));
  }
  ::close(out[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!timed_out && WIFEXITED(status)) res.code = WEXITSTATUS(status);
  if (timed_out) res.output += "(timed out after " + std::to_string(timeout.count()) + " ms)";
  while (!res.output.empty() && (res.output.back() == '\n' || res.output.back() == '\r')) res.output.pop_back();
  return res;
}

RemoteHosts::RemoteHosts(const Placement& p, const fs::path& run_dir, int domain) : p_(p), run_dir_(run_dir) {
  const std::string leaf = fs::absolute(run_dir).lexically_normal().filename().string();
  for (const auto& name : p.remoteHosts())
    // the host's name in it too: hosts that share a file system (namespaces, NFS) keep apart
    staging_[name] = p.hosts.at(name).work_dir + "/" + leaf + "-d" + std::to_string(domain) + "-" + name;
}

std::vector<std::string> RemoteHosts::ssh(const PlacedHost& h, const std::string& command) const {
  // BatchMode: never a password prompt (no terminal to answer it); ConnectTimeout: a host that
  // is down fails the start-up instead of hanging it.
  std::vector<std::string> a = {sshProgram(), "-T", "-o", "BatchMode=yes", "-o", "ConnectTimeout=5"};
  a.insert(a.end(), h.ssh_options.begin(), h.ssh_options.end());
  a.push_back(h.ssh);
  if (!command.empty()) a.push_back(command);
  return a;
}

namespace {
// fn(host name, staging dir) for every remote host at once (an ssh handshake costs 0.1-1 s): the
// messages of those that failed.
template <class Fn>
std::vector<std::string> onEveryHost(const std::map<std::string, std::string>& staging, Fn fn) {
  std::vector<std::string> errors(staging.size());
  std::vector<std::thread> threads;
  size_t k = 0;
  for (const auto& [name, dir] : staging) {
    // each thread waits for the ssh it started: its PR_SET_PDEATHSIG is that thread's
    threads.emplace_back([&, k, name = name, dir = dir] { errors[k] = fn(name, dir); });
    ++k;
  }
  for (auto& t : threads) t.join();
  errors.erase(std::remove(errors.begin(), errors.end(), std::string()), errors.end());
  return errors;
}
}  // namespace

std::vector<std::string> RemoteHosts::servicesOn(const std::string& host) const {
  std::vector<std::string> s;
  for (const auto& [svc, h] : p_.services)
    if (h == host) s.push_back(svc);
  return s;
}

namespace {
// A private temporary directory, removed with everything in it when it goes.
struct TempDir {
  fs::path path;
  TempDir() {
    std::string t = (fs::temp_directory_path() / "scvbench-stage-XXXXXX").string();
    if (!::mkdtemp(t.data()))
      throw std::runtime_error("cannot create a temporary directory: " + std::string(std::strerror(errno)));
    path = t;
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};
}  // namespace

void RemoteHosts::stage(const std::vector<fs::path>& files, const std::string& keystore) const {
  // one ssh per host: a tar stream of the files into a fresh staging directory
  std::string local_tar = "tar -cf -";
  for (const auto& f : files)
    local_tar += " -C " + shellQuote(fs::absolute(f).parent_path().string()) + " " + shellQuote(f.filename().string());
  // each host's part of the keystore, laid out as in the keystore, under kSecurityDir
  std::optional<TempDir> keys;
  if (!keystore.empty()) {
    keys.emplace();
    for (const auto& [name, dir] : staging_) {
      const fs::path root = keys->path / name / kSecurityDir;
      for (const auto& rel : keystoreFilesFor(servicesOn(name))) {
        fs::create_directories((root / rel).parent_path());
        fs::copy_file(fs::path(keystore) / rel, root / rel);
      }
    }
  }
  const auto errors = onEveryHost(staging_, [&](const std::string& name, const std::string& dir) -> std::string {
    const PlacedHost& h = p_.hosts.at(name);
    std::string pipeline = local_tar;
    if (keys) pipeline += " -C " + shellQuote((keys->path / name).string()) + " " + kSecurityDir;
    pipeline += " | ";
    for (const auto& a : ssh(h, "rm -rf " + shellQuote(dir) + " && mkdir -p " + shellQuote(dir) + " && tar -C " +
                                    shellQuote(dir) + " -xf -"))
      pipeline += shellQuote(a) + " ";
    const CommandResult r = runCommand({"sh", "-c", pipeline}, "", std::chrono::seconds(30));
    return r.code == 0 ? "" : "host " + name + " (" + h.ssh + "): cannot stage the run in " + dir + ": " + r.output;
  });
  if (!errors.empty()) throw std::runtime_error(errors.front());
}

std::vector<std::string> RemoteHosts::launcher(const PlacedHost& h, int realtime_priority) const {
  std::vector<std::string> a = ssh(h, "");
  a.push_back("--");
  std::vector<std::string> far = {h.bin_dir + "/scvbench", "remote-exec", "--chdir", stagingDir(h)};
  if (realtime_priority > 0) far.insert(far.end(), {"--realtime-priority", std::to_string(realtime_priority)});
  far.push_back("--");
  for (const auto& s : quotedArgs(far)) a.push_back(s);
  return a;
}

std::vector<std::string> RemoteHosts::quotedArgs(const std::vector<std::string>& argv) {
  std::vector<std::string> q;
  for (const auto& a : argv) q.push_back(shellQuote(a));
  return q;
}

std::vector<std::string> RemoteHosts::collect(const std::vector<std::string>& skip) const {
  std::string excludes;
  for (const auto& s : skip) excludes += " --exclude=" + shellQuote("./" + s);
  return onEveryHost(staging_, [&](const std::string& name, const std::string& dir) -> std::string {
    const PlacedHost& h = p_.hosts.at(name);
    std::string pipeline;
    for (const auto& a : ssh(h, "tar -C " + shellQuote(dir) + excludes + " -cf - .")) pipeline += shellQuote(a) + " ";
    // --skip-old-files: the supervisor's files of the same name win
    pipeline += "| tar -C " + shellQuote(run_dir_.string()) + " --skip-old-files -xf -";
    const CommandResult get = runCommand({"sh", "-c", pipeline}, "", std::chrono::seconds(60));
    if (get.code != 0) return "host " + name + ": cannot fetch " + dir + " (left there): " + get.output;
    const CommandResult rm = runCommand(ssh(h, "rm -rf " + shellQuote(dir)), "", std::chrono::seconds(15));
    return rm.code == 0 ? "" : "host " + name + ": cannot remove " + dir + ": " + rm.output;
  });
}

}  // namespace scv::supervisor
