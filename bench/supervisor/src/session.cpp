#include "scv/supervisor/session.hpp"

#include <csignal>
#include <iomanip>
#include <ostream>
#include <thread>

#include "scv/dds/lockstep.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/supervisor/bench_map.hpp"
#include "scv/supervisor/security.hpp"

namespace fs = std::filesystem;

namespace scv::supervisor {
using namespace scv::dds;

Session::Session(const RunInput& in, const RunOptions& opt, const RunSite& site, std::ostream& log)
    : in_(in),
      opt_(opt),
      site_(site),
      log_(log),
      remote_(in.placement && !in.placement->remoteHosts().empty()
                  ? std::make_unique<RemoteHosts>(*in.placement, site.dir, site.domain)
                  : nullptr),
      network_(
          networkOn(in.network, in.placement ? &*in.placement : nullptr, in.placement ? in.placement->supervisor : "")),
      participant_(site.domain, "supervisor", site.qos, network_, SecurityConfig{in.security_dir, kSupervisorIdentity}),
      rec_(participant_, site.dir, notify_, in.mode == Mode::kLockstep),
      clock_(participant_.makeWriter<BenchClock>()),
      events_(participant_.makeWriter<BenchEvent>()) {
  // the services hold the domain's lock too: it is free only once the last of them has ended
  if (site.lease_fd >= 0) services_.inheritFd(site.lease_fd);
}

void Session::fail(int code, const std::string& error) {
  if (code_ == 0) {
    code_ = code;
    error_ = error;
  }
}

bool Session::check(bool stopping) {
  // A recording that cannot be written ends the run like any failure (also while stopping): the
  // run's results would be incomplete without anyone knowing.
  if (const std::string e = rec_.writeError(); !e.empty()) fail(1, "cannot record " + e);
  if (const std::string e = rec_.failedService(); !e.empty()) fail(1, "service " + e);
  for (const auto& e : services_.poll()) {
    if (killed_by_fault_.erase(e.name) && !e.exited) continue;  // the process fault's own SIGKILL/SIGTERM
    if (!stopping || !e.ok()) fail(1, "service " + e.name + " " + e.describe());
  }
  for (const auto& s : rec_.lostFor(
           std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(in_.bench.liveliness_timeout_s))))
    if (!stopping && !down_by_fault_.count(s)) fail(1, "service " + s + " lost DDS liveliness (hung or killed)");
  if (shutdownRequested()) {
    if (opt_.until_stopped)
      stop_is_normal_ = true;  // `up`: Ctrl-C, SIGTERM or `scvbench down` is how it ends
    else
      fail(1, "interrupted");
  }
  return ok();
}

void Session::event(int severity, const std::string& kind, const std::string& text, double t) {
  BenchEvent e = makeBenchEvent(severity, kind, text, t, ticks_done_);
  events_->publish(e);
}

bool Session::publishClock(int64_t tick, double t, ClockPhase phase, int64_t epoch_ns) {
  BenchClock c;
  c.header().t_s(t);
  c.header().tick(tick);
  c.dt_s(in_.scenario.tickPeriod());
  c.phase(static_cast<int>(phase));
  c.epoch_monotonic_ns(epoch_ns);
  c.sent_monotonic_ns(monotonicNowNs());
  return clock_->publish(c);
}

void Session::progress(double t, bool final_line) {
  if (!opt_.progress) return;
  if (!final_line && Clock::now() - last_progress_ < std::chrono::milliseconds(250)) return;
  last_progress_ = Clock::now();
  log_ << "\r  " << toString(in_.mode) << "  t = " << std::fixed << std::setprecision(3) << t << " / "
       << in_.scenario.duration_s << " s" << std::defaultfloat << std::flush;
  if (final_line) log_ << "\n";
}

std::vector<std::string> Session::serviceArgv(const std::string& name) const {
  const Placement* p = in_.placement ? &*in_.placement : nullptr;
  const PlacedHost* host = p ? &p->hostOf(name) : nullptr;
  // on another host the paths are its staging directory's (stageRemoteHosts copied the files there)
  const bool remote = host && host->remote();
  const std::string dir = remote ? remote_->stagingDir(*host) : site_.dir.string();
  const std::string bin = remote ? host->bin_dir + "/scv-" + name : (fs::path(opt_.bin_dir) / ("scv-" + name)).string();
  const std::string scenario =
      remote ? dir + "/" + site_.resolved_scenario.filename().string() : site_.resolved_scenario.string();
  const std::string qos = remote ? dir + "/" + fs::path(site_.qos).filename().string() : site_.qos;
  std::vector<std::string> a = {bin,      "--scenario",       scenario,    "--domain", std::to_string(site_.domain),
                                "--mode", toString(in_.mode), "--run-dir", dir,        "--qos",
                                qos};
  for (const auto& o : networkOn(in_.network, p, host ? host->name : "").args()) a.push_back(o);
  if (remote) a.push_back("--remote-clock");
  if (!in_.security_dir.empty())  // on another host: the copy of its own identity's files (stageRemoteHosts)
    a.insert(a.end(),
             {"--security-dir", remote ? dir + "/" + std::string(RemoteHosts::kSecurityDir) : in_.security_dir});
  return a;
}

void Session::spawnService(const std::string& name, const std::vector<std::string>& extra_args,
                           const std::string& log) {
  std::vector<std::string> argv = serviceArgv(name);
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  const PlacedHost* host = in_.placement ? &in_.placement->hostOf(name) : nullptr;
  // SCHED_FIFO reaches local services by inheritance (run_bench.cpp), placed ones through remote-exec
  const int rt = in_.mode == scv::dds::Mode::kRealtime ? in_.bench.realtime_priority : 0;
  if (host && host->remote())
    services_.spawnRemote(name, host->name, remote_->launcher(*host, rt), RemoteHosts::quotedArgs(argv), log);
  else
    services_.spawn(name, argv, log);
}

void Session::killByFault(const std::string& service, int signal) {
  killed_by_fault_.insert(service);
  down_by_fault_.insert(service);
  services_.signal(service, signal ? signal : SIGKILL);
}

void Session::pauseByFault(const std::string& service) {
  down_by_fault_.insert(service);
  services_.signal(service, SIGSTOP);
}

void Session::resumeByFault(const std::string& service) {
  services_.signal(service, SIGCONT);
  down_by_fault_.erase(service);
}

bool Session::restart(const std::string& service, const std::vector<std::string>& extra_args) {
  if (in_.mode == Mode::kRealtime && in_.placement && in_.placement->hostOf(service).remote()) {
    // its --epoch is in this host's CLOCK_MONOTONIC, meaningless on another host
    fail(1, "cannot restart " + service + " on host " + in_.placement->hostOf(service).name +
                " in real time (a restarted service on another host has no start sample to take bench time from)");
    return false;
  }
  try {
    spawnService(service, extra_args, (site_.dir / run_file::restartLog(service, ++restarts_)).string());
  } catch (const std::exception& e) {
    fail(1, "cannot restart " + service + ": " + e.what());
    return false;
  }
  return true;
}

void Session::stop() {
  for (const auto& s : down_by_fault_) services_.signal(s, SIGCONT);  // a paused one must hear the stop
  publishClock(ticks_done_, tickTime(ticks_done_, in_.scenario.tickPeriod()), ClockPhase::kStop);
  const auto grace = std::chrono::duration<double>(in_.bench.shutdown_grace_s);
  const auto deadline = Clock::now() + grace;
  while (!services_.running().empty() && Clock::now() < deadline) {
    check(true);
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  for (const auto& e : services_.stop(std::chrono::duration_cast<std::chrono::milliseconds>(grace) / 2))
    if (!e.ok()) fail(1, "service " + e.name + " " + e.describe() + " while stopping");
  events_->waitAcknowledged(std::chrono::milliseconds(500));
  rec_.flush();
  if (remote_)  // what the services wrote on their hosts (can.log, real-time period logs)
    for (const auto& e : remote_->collect({site_.resolved_scenario.filename().string(),
                                           fs::path(site_.qos).filename().string(), RemoteHosts::kSecurityDir}))
      log_ << "scvbench run: " << e << "\n";
  if (in_.mode == Mode::kLockstep) rec_.writeHopLatency(site_.dir / run_file::kHopLatency);
  check(true);  // a write error of the last flush
}

}  // namespace scv::supervisor
