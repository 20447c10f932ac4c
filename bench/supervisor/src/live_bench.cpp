#include "scv/supervisor/live_bench.hpp"

#include <signal.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "scv/common/json.hpp"
#include "scv/dds/participant.hpp"
#include "scv/supervisor/bench_map.hpp"
#include "scv/supervisor/security.hpp"

namespace fs = std::filesystem;

namespace scv::supervisor {
using namespace scv::dds;

namespace {
// The state file's directory when no $SCVBENCH_UP_STATE names the file: these are shared places
// (/tmp above all), so the directory must be the user's alone.
bool defaultLocation() {
  const char* p = std::getenv("SCVBENCH_UP_STATE");
  return !(p && *p);
}
}  // namespace

std::string liveStatePath() {
  if (const char* p = std::getenv("SCVBENCH_UP_STATE"); p && *p) return p;
  if (const char* x = std::getenv("XDG_RUNTIME_DIR"); x && *x)
    return (fs::path(x) / "scvbench-up" / "current.json").string();
  return "/tmp/scvbench-up-" + std::to_string(::getuid()) + "/current.json";
}

long long processStartTime(pid_t pid) {
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  // field 2 (comm) is in parentheses and may hold spaces: count fields after its last ')'
  const size_t close = stat.rfind(')');
  if (close == std::string::npos) return -1;
  std::istringstream rest(stat.substr(close + 1));
  std::string field;
  for (int i = 3; i <= 22; ++i)
    if (!(rest >> field)) return -1;
  try {
    return std::stoll(field);
  } catch (const std::exception&) {
    return -1;
  }
}

std::string processExe(pid_t pid) {
  std::error_code ec;
  std::string exe = fs::read_symlink("/proc/" + std::to_string(pid) + "/exe", ec).string();
  if (ec) return "";
  // a bench rebuilt while it is up still runs its (now unlinked) executable: the same program
  const std::string deleted = " (deleted)";
  if (exe.size() > deleted.size() && exe.compare(exe.size() - deleted.size(), deleted.size(), deleted) == 0)
    exe.resize(exe.size() - deleted.size());
  return exe;
}

void ensurePrivateDir(const std::string& dir) {
  if (::mkdir(dir.c_str(), 0700) != 0 && errno != EEXIST)
    throw std::runtime_error("cannot create " + dir + ": " + std::strerror(errno));
  struct stat st {};
  if (::lstat(dir.c_str(), &st) != 0) throw std::runtime_error("cannot stat " + dir + ": " + std::strerror(errno));
  if (!S_ISDIR(st.st_mode)) throw std::runtime_error(dir + " is not a directory (refusing to keep bench state in it)");
  if (st.st_uid != ::getuid())
    throw std::runtime_error(dir + " is owned by uid " + std::to_string(st.st_uid) + ", not by you (uid " +
                             std::to_string(::getuid()) + "): refusing to keep bench state in it");
  if ((st.st_mode & 0777) != 0700 && ::chmod(dir.c_str(), 0700) != 0)
    throw std::runtime_error("cannot make " + dir + " private (mode 0700): " + std::strerror(errno));
}

void writeLiveState(const LiveBenchState& s) {
  const fs::path p = liveStatePath();
  std::error_code ec;
  if (defaultLocation())
    ensurePrivateDir(p.parent_path().string());
  else
    fs::create_directories(p.parent_path(), ec);
  scv::common::Json j = scv::common::Json::object();
  j.set("pid", static_cast<long>(s.pid));
  j.set("domain", s.domain);
  j.set("run_dir", s.run_dir);
  j.set("scenario", s.scenario);
  j.set("qos", s.qos);
  scv::common::Json net = scv::common::Json::array();
  for (const auto& a : s.network) net.push(a);
  j.set("network", net);
  j.set("security_dir", s.security_dir);
  scv::common::Json down = scv::common::Json::array();
  for (const auto& d : s.down) down.push(d);
  j.set("down", down);
  // what `down` checks before it signals the pid: that it is still this process
  j.set("exe", processExe(s.pid));
  j.set("start_time", processStartTime(s.pid));
  // written to a temporary file and renamed: a reader never sees half a file
  const fs::path tmp = p.string() + ".tmp";
  scv::common::writeJsonFile(tmp.string(), j);
  fs::permissions(tmp, fs::perms::owner_read | fs::perms::owner_write, ec);
  fs::rename(tmp, p, ec);
  if (ec) throw std::runtime_error("cannot write " + p.string() + ": " + ec.message());
}

LiveBenchState readLiveState() {
  const std::string p = liveStatePath();
  if (!fs::exists(p))
    throw std::runtime_error("no bench is up (no " + p + "; start one with 'scvbench up SCENARIO.yaml')");
  const auto refuse = [&](const std::string& why) {
    throw std::runtime_error("no bench is up (refusing " + p + ": " + why + ")");
  };
  if (defaultLocation()) {
    struct stat d {};
    const std::string dir = fs::path(p).parent_path().string();
    if (::lstat(dir.c_str(), &d) != 0 || !S_ISDIR(d.st_mode) || d.st_uid != ::getuid() || (d.st_mode & 077) != 0)
      refuse("its directory " + dir + " is not yours alone (a directory of mode 0700 owned by uid " +
             std::to_string(::getuid()) + ")");
  }
  struct stat f {};
  if (::lstat(p.c_str(), &f) != 0 || !S_ISREG(f.st_mode)) refuse("not a regular file");
  if (f.st_uid != ::getuid())
    refuse("owned by uid " + std::to_string(f.st_uid) + ", not by you (uid " + std::to_string(::getuid()) + ")");
  LiveBenchState s;
  try {
    const YAML::Node n = YAML::LoadFile(p);  // JSON is YAML
    s.pid = n["pid"].as<pid_t>();
    s.domain = n["domain"].as<int>();
    s.run_dir = n["run_dir"].as<std::string>();
    s.scenario = n["scenario"].as<std::string>();
    s.qos = n["qos"].as<std::string>();
    if (n["network"]) s.network = n["network"].as<std::vector<std::string>>();
    if (n["security_dir"]) s.security_dir = n["security_dir"].as<std::string>();
    if (n["down"]) s.down = n["down"].as<std::vector<std::string>>();
    s.exe = n["exe"].as<std::string>();
    // a Json number is a double, which may be written as 1e+08: read back as one
    s.start_time = static_cast<long long>(n["start_time"].as<double>());
  } catch (const std::exception& e) {
    throw std::runtime_error("no bench is up (" + p + " is unreadable: " + e.what() + ")");
  }
  if (s.pid <= 0 || (::kill(s.pid, 0) != 0 && errno == ESRCH))
    throw std::runtime_error("no bench is up (" + p + " names process " + std::to_string(s.pid) + ", which has ended)");
  // The pid alone proves nothing: it may have been reused, or the file forged (pid 1 is alive).
  const std::string exe = processExe(s.pid);
  const long long start = processStartTime(s.pid);
  if (s.exe.empty() || exe != s.exe || start < 0 || start != s.start_time)
    refuse("process " + std::to_string(s.pid) + " is not the bench's supervisor (it runs " +
           (exe.empty() ? std::string("an executable that cannot be read") : exe) + ", started at " +
           std::to_string(start) + "; the file names " + (s.exe.empty() ? std::string("none") : s.exe) +
           ", started at " + std::to_string(s.start_time) + ")");
  return s;
}

void removeLiveState(pid_t owner) {
  try {
    const YAML::Node n = YAML::LoadFile(liveStatePath());
    if (n["pid"].as<pid_t>() != owner) return;
  } catch (const std::exception&) {
    return;
  }
  std::error_code ec;
  fs::remove(liveStatePath(), ec);
}

FaultCommand toIdl(const scv::faults::FaultCommand& cmd) {
  FaultCommand c;
  c.header().t_s(cmd.spec.start_s);
  c.header().tick(-1);  // not from the bench clock: the services stamp what they apply
  c.id(cmd.spec.id);
  c.action(static_cast<int32_t>(cmd.action));
  c.kind(cmd.spec.kind);
  c.target(cmd.spec.target);
  c.start_s(cmd.spec.start_s);
  c.duration_s(scv::faults::durationToIdl(cmd.spec.duration_s));
  for (const auto& [k, v] : scv::faults::paramsToKeyValues(cmd.spec.params)) {
    KeyValue kv;
    kv.key(k);
    kv.value(v);
    c.params().push_back(kv);
  }
  return c;
}

scv::faults::FaultCommand fromIdl(const FaultCommand& c) {
  scv::faults::FaultCommand cmd;
  cmd.action = c.action() == static_cast<int32_t>(FaultAction::kClear) ? scv::faults::FaultCommand::Action::kClear
                                                                       : scv::faults::FaultCommand::Action::kInject;
  cmd.spec.id = c.id().to_string();
  cmd.spec.kind = c.kind().to_string();
  cmd.spec.target = c.target().to_string();
  cmd.spec.start_s = c.start_s();
  cmd.spec.duration_s = scv::faults::durationFromIdl(c.duration_s());
  std::vector<std::pair<std::string, std::string>> kv;
  for (const auto& p : c.params()) kv.emplace_back(p.key().to_string(), p.value().to_string());
  cmd.spec.params = scv::faults::paramsFromKeyValues(kv);
  return cmd;
}

bool signalLiveBench(const LiveBenchState& s, std::ostream& err) {
  // readLiveState() has checked that the pid is the bench's supervisor (executable, start time);
  // a pidfd taken now and the start time checked again close the gap in which the process could
  // end and its pid be reused: the signal goes to the process checked, or to none.
  const int pidfd = static_cast<int>(::syscall(SYS_pidfd_open, s.pid, 0));
  if (pidfd < 0 || processStartTime(s.pid) != s.start_time) {
    if (pidfd >= 0) ::close(pidfd);
    err << "process " << s.pid << " ended before it could be stopped";
    return false;
  }
  const long sent = ::syscall(SYS_pidfd_send_signal, pidfd, SIGTERM, nullptr, 0);
  ::close(pidfd);
  if (sent != 0) {
    err << "cannot signal process " << s.pid << ": " << std::strerror(errno);
    return false;
  }
  return true;
}

bool publishFaultCommand(const scv::faults::FaultCommand& cmd, const LiveBenchState& bench, std::ostream& err,
                         std::chrono::milliseconds match_timeout, const std::string& identity) {
  if (!bench.security_dir.empty()) checkKeystore(bench.security_dir, {identity});
  Participant p(bench.domain, "scvbench", bench.qos.empty() ? defaultQosFile() : bench.qos,
                parseNetworkArgs(bench.network), SecurityConfig{bench.security_dir, identity});
  auto w = p.makeWriter<FaultCommand>();
  // A service a process fault took down has no reader to match (a new participant never
  // discovers a dead one; a paused one is dropped after its 2 s lease) and would make every
  // later command wait out the timeout and fail.
  const int expected = kServiceAndRecorderReaders - static_cast<int>(bench.down.size());
  if (!w->waitMatched(expected, match_timeout)) {
    err << "the bench on DDS domain " << bench.domain << " does not answer (" << w->matchedReaders() << " of "
        << expected << " fault-command readers matched";
    if (!bench.down.empty()) {
      err << "; down by a process fault:";
      for (const auto& d : bench.down) err << " " << d;
    }
    err << ")\n";
    return false;
  }
  FaultCommand c = toIdl(cmd);
  if (!w->publish(c) || !w->waitAcknowledged(std::chrono::milliseconds(3000))) {
    err << "the fault command was not acknowledged by the bench on DDS domain " << bench.domain << "\n";
    return false;
  }
  return true;
}

}  // namespace scv::supervisor
