#include "scv/supervisor/startup.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <fstream>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "scv/common/config.hpp"
#include "scv/common/line_file.hpp"
#include "scv/faults/fault_schedule.hpp"
#include "scv/supervisor/bench_map.hpp"
#include "scv/supervisor/security.hpp"
#include "scv/supervisor/session.hpp"

namespace fs = std::filesystem;

namespace scv::supervisor {
namespace {

std::string utcStamp() {
  std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", &tm);
  return buf;
}

}  // namespace

RunInput loadRunInput(const RunOptions& opt) {
  RunInput in;
  std::vector<std::string> sets = opt.sets;
  if (opt.mode) sets.push_back("mode=" + *opt.mode);
  in.scenario = scv::hil::loadScenario(opt.scenario, sets);
  in.bench = scv::hil::readBenchSettings(in.scenario);
  // Validated before anything starts: an unknown kind, target or parameter is bad input (exit 2)
  // naming file, key and line and listing the valid names.
  in.faults = scv::faults::parseFaults(in.scenario.faults, in.scenario.file);
  in.mode = scv::dds::parseMode(in.scenario.mode);
  in.network = readNetwork(in.scenario);
  in.security_dir = readSecurityDir(in.scenario);
  if (!in.security_dir.empty()) {
    std::vector<std::string> ids(std::begin(scv::hil::kServiceNames), std::end(scv::hil::kServiceNames));
    ids.emplace_back(kSupervisorIdentity);
    try {
      checkKeystore(in.security_dir, ids);
    } catch (const SecurityError& e) {
      scv::common::ConfigReader bench(in.scenario.bench, in.scenario.file, "bench");
      throw scv::common::ConfigError(in.scenario.file, "bench.security.dir", bench.child("security").lineOf("dir"),
                                     e.what());
    }
  }
  if (!opt.placement.empty())
    in.placement = loadPlacement(
        opt.placement, std::vector<std::string>(std::begin(scv::hil::kServiceNames), std::end(scv::hil::kServiceNames)),
        fs::absolute(opt.bin_dir).lexically_normal().string());
  // Lockstep takes process.kill of the sensor-emulator, mpc or gateway, for the rest of the run or
  // (duration_s) with a restart: the supervisor drops it from the tick barrier and marks its
  // topic on its behalf, and a restarted process joins at a tick (--resume); what it cannot do
  // yet is rejected up front, naming the rule.
  // Real time on other hosts: a restarted service there could not take bench time from the start
  // sample it missed (its --epoch is in this host's clock).
  if (in.mode == scv::dds::Mode::kRealtime && in.placement)
    for (size_t i = 0; i < in.faults.size(); ++i) {
      const auto& f = in.faults[i];
      if (f.kind == "process.kill" && f.duration_s && in.placement->hostOf(f.target).remote())
        throw scv::common::ConfigError(
            in.scenario.file, "faults[" + std::to_string(i) + "].duration_s", 0,
            "process.kill of " + f.target + " with a restart (duration_s) in real time: " + f.target +
                " is placed on host " + in.placement->hostOf(f.target).name + " (" + opt.placement +
                "), where a restarted service has no start "
                "sample; kill it for the rest of the run, or place it on the supervisor's host");
    }
  if (in.mode == scv::dds::Mode::kLockstep)
    for (size_t i = 0; i < in.faults.size(); ++i) {
      const auto& f = in.faults[i];
      if (scv::faults::classOf(f) != scv::faults::FaultClass::kProcess) continue;
      const std::string key = "faults[" + std::to_string(i) + "]";
      if (f.kind != "process.kill")
        throw scv::common::ConfigError(in.scenario.file, key + ".kind", 0,
                                       f.kind +
                                           " needs mode: realtime (lockstep: a resumed service would have to "
                                           "skip the ticks it missed, not supported; use process.kill, or "
                                           "mode: realtime)");
      if (f.target == "plant")
        throw scv::common::ConfigError(in.scenario.file, key + ".target", 0,
                                       "process.kill of the plant needs mode: realtime (in lockstep the plant "
                                       "paces the bench clock: every tick starts with its truth)");
    }
  return in;
}

fs::path runDirFor(const RunOptions& opt, const scv::hil::Scenario& s) {
  return opt.out_dir.empty() ? fs::path("runs") / (s.name + "-" + utcStamp()) : fs::path(opt.out_dir);
}

void writeResolvedScenario(const fs::path& path, const scv::hil::Scenario& s) {
  // `file` and `vehicle_file` record where the scenario came from; they are not scenario keys, so
  // they go in a comment (the resolved `vehicle:` section holds every vehicle parameter anyway).
  YAML::Node copy = YAML::Clone(s.resolved);
  copy.remove("file");
  copy.remove("vehicle_file");
  YAML::Emitter e;
  e << copy;
  std::ostringstream f;
  f << "# Fully resolved scenario written by scvbench run from " << s.file << " (vehicle base "
    << (s.vehicle_file.empty() ? "built-in defaults" : s.vehicle_file) << "); the services are started with it.\n"
    << e.c_str() << "\n";
  scv::common::writeWholeFile(path.string(), f.str());
}

RealtimeScheduling::RealtimeScheduling(int priority, std::string& why) {
  old_policy_ = ::sched_getscheduler(0);
  ::sched_getparam(0, &old_param_);
  sched_param p{};
  p.sched_priority = priority;
  if (::sched_setscheduler(0, SCHED_FIFO, &p) != 0) {
    why = std::string("cannot switch to SCHED_FIFO: ") + std::strerror(errno) +
          " (needs root, CAP_SYS_NICE or an rtprio limit; set bench.realtime_priority: 0 to run without)";
    return;
  }
  active_ = true;
}

RealtimeScheduling::~RealtimeScheduling() {
  if (active_) ::sched_setscheduler(0, old_policy_, &old_param_);
}

void stageRemoteHosts(Session& s) {
  if (!s.remoteHosts()) return;
  try {
    s.remoteHosts()->stage({s.site().resolved_scenario, s.site().qos}, s.input().security_dir);
  } catch (const std::exception& e) {
    s.fail(1, e.what());
  }
}

void startServices(Session& s) {
  const auto& sc = s.input().scenario;
  try {
    for (const char* name : scv::hil::kServiceNames) {
      if (!s.ok()) break;
      s.spawnService(name, {}, (s.site().dir / run_file::serviceLog(name)).string());
    }
  } catch (const std::exception& e) {
    s.fail(1, e.what());
  }
  s.log() << "scvbench run: " << sc.name << " (" << toString(s.input().mode) << ", " << sc.ticks() << " ticks of "
          << sc.tickPeriod() * 1e3 << " ms, DDS domain " << s.site().domain << ") -> " << s.site().dir.string() << "\n";

  const double timeout_s = s.input().bench.startup_timeout_s;
  const auto t0 = Session::Clock::now();
  const auto deadline = t0 + std::chrono::duration<double>(timeout_s);
  std::vector<std::string> not_ready;
  while (s.ok() && s.check(false)) {
    if (s.recorder().allReady(not_ready) && s.recorder().dataMatched() &&
        s.clock().matchedReaders() >= kServiceAndRecorderReaders) {
      if (s.remoteHosts())  // placed runs: what ssh and discovery across hosts cost
        s.log() << "scvbench run: services ready in "
                << std::chrono::duration<double>(Session::Clock::now() - t0).count() << " s\n";
      break;
    }
    if (Session::Clock::now() > deadline) {
      std::string list;
      for (auto& n : not_ready) list += (list.empty() ? "" : ", ") + n;
      s.fail(1, "services not ready within " + std::to_string(timeout_s) +
                    " s (not ready: " + (list.empty() ? "topics not matched" : list) + ")");
      break;
    }
    s.notifier().waitFor(std::chrono::milliseconds(20));
  }
}

}  // namespace scv::supervisor
