#include "scv/supervisor/run_bench.hpp"

#include <chrono>
#include <csignal>
#include <filesystem>
#include <iomanip>
#include <optional>
#include <ostream>
#include <sstream>

#include "scv/common/config.hpp"
#include "scv/common/run_dir.hpp"
#include "scv/dds/domain_lease.hpp"
#include "scv/dds/lockstep.hpp"
#include "scv/supervisor/bench_map.hpp"
#include "scv/supervisor/lockstep_driver.hpp"
#include "scv/supervisor/realtime_driver.hpp"
#include "scv/supervisor/session.hpp"
#include "scv/supervisor/startup.hpp"
#include "scv/supervisor/summary.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace scv::supervisor {
namespace {

RunResult refused(std::ostream& log, int code, const std::string& message, const std::string& error) {
  log << "scvbench run: " << message << "\n";
  RunResult r;
  r.exit_code = code;
  r.error = error;
  return r;
}

}  // namespace

std::string serviceBinDir() {
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : self.parent_path().string();
}

RunResult runBench(const RunOptions& opt, std::ostream& log) {
  const auto wall0 = Clock::now();

  // ---- input: scenario (+ --set, --mode) and the bench section -> exit 2 on any error
  RunInput in;
  try {
    in = loadRunInput(opt);
  } catch (const scv::common::ConfigError& e) {
    return refused(log, 2, e.what(), e.what());
  } catch (const std::invalid_argument& e) {
    return refused(log, 2, opt.scenario + ": " + e.what(), e.what());
  }

  // bench.realtime_priority (real time): SCHED_FIFO for this process before it creates a thread
  // or a service, so that all of them inherit it (fork and exec keep the policy); restored when
  // the run returns. A machine that does not allow it fails the run here, before anything starts.
  std::optional<RealtimeScheduling> rt_sched;
  if (in.mode == scv::dds::Mode::kRealtime && in.bench.realtime_priority > 0) {
    std::string why;
    rt_sched.emplace(in.bench.realtime_priority, why);
    if (!why.empty())
      return refused(log, 1, "bench.realtime_priority " + std::to_string(in.bench.realtime_priority) + ": " + why, why);
  }

  std::optional<scv::dds::DomainLease> lease;
  try {
    lease.emplace(scv::dds::DomainLease::acquire(opt.domain ? opt.domain : in.bench.domain));
  } catch (const std::invalid_argument& e) {
    return refused(log, 2, e.what(), e.what());
  } catch (const std::exception& e) {
    return refused(log, 1, e.what(), e.what());
  }

  RunSite site;
  site.domain = lease->id();
  site.lease_fd = lease->fd();
  site.dir = runDirFor(opt, in.scenario);
  try {
    scv::common::prepareRunDir(site.dir);
  } catch (const scv::common::ConfigError& e) {
    return refused(log, 2, e.what(), e.what());
  }
  std::error_code ec;
  fs::create_directories(site.dir / run_file::kLogs, ec);
  if (ec) {
    std::ostringstream msg;
    msg << "cannot create " << site.dir << ": " << ec.message();
    return refused(log, 2, msg.str(), "cannot create output directory");
  }
  RunResult result;
  result.out_dir = site.dir.string();
  site.resolved_scenario = site.dir / run_file::kResolvedScenario;
  try {
    writeResolvedScenario(site.resolved_scenario, in.scenario);
  } catch (const std::exception& e) {
    return refused(log, 1, std::string("cannot write the resolved scenario: ") + e.what(), e.what());
  }
  // held until the recordings are closed: a run that fills the disk still writes its summary.json
  scv::common::SummaryReserve summary_space(site.dir);
  site.qos = opt.qos.empty() ? scv::dds::defaultQosFile() : opt.qos;

  scv::dds::installShutdownHandlers();  // Ctrl-C / SIGTERM: stop the services, keep what was recorded
  std::signal(SIGPIPE, SIG_IGN);

  Recording recording;
  int code = 0;
  std::string error;
  {
    Session session(in, opt, site, log);
    stageRemoteHosts(session);
    if (session.ok()) startServices(session);
    const auto loop0 = Clock::now();
    if (session.ok()) {
      session.event(0, "run_started", in.scenario.name + " " + toString(in.mode), 0.0);
      if (in.mode == scv::dds::Mode::kLockstep)
        LockstepDriver(session).run();
      else
        RealtimeDriver(session).run();
      result.loop_wall_s = std::chrono::duration<double>(Clock::now() - loop0).count();
      const double t_end = scv::dds::tickTime(session.ticksDone(), in.scenario.tickPeriod());
      session.progress(t_end, true);
      if (session.ok())
        session.event(0, "run_completed", in.scenario.name, t_end);
      else
        session.event(2, "run_failed", session.error(), t_end);
    }
    session.stop();
    recording = session.recorder().recording();
    result.ticks_done = session.ticksDone();
    code = session.code();
    error = session.error();
  }  // recorder, participant and CSV files closed here (everything flushed)

  result.wall_s = std::chrono::duration<double>(Clock::now() - wall0).count();
  result.exit_code = code;
  result.error = error;

  summary_space.release();
  scv::hil::RunVerdict verdict;
  try {
    verdict = writeSummary(site.dir / run_file::kSummary, {in, site.domain, rt_sched.has_value(), result}, recording);
  } catch (const std::exception& e) {
    log << "scvbench run: cannot write summary.json: " << e.what() << "\n";
    if (result.exit_code == 0)
      result.exit_code = 1, result.error = std::string("cannot write summary.json: ") + e.what();
  }
  if (result.exit_code == 0 && verdict.verdict == "failed") result.exit_code = 1, result.error = verdict.failure;

  std::string degraded;
  for (const auto& why : verdict.reasons) degraded += (degraded.empty() ? " (degraded: " : "; ") + why;
  if (!degraded.empty()) degraded += ")";
  if (result.exit_code == 0)
    log << "scvbench run: completed " << result.ticks_done << " ticks in " << std::setprecision(3) << result.wall_s
        << " s" << degraded << "; results in " << site.dir.string() << "\n";
  else
    log << "scvbench run: FAILED: " << result.error << " (after " << result.ticks_done
        << " ticks); what was recorded is in " << site.dir.string() << "\n";
  return result;
}

}  // namespace scv::supervisor
