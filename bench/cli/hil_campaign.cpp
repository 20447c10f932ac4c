// scvbench campaign: a campaign file's runs (scv/hil/campaign.hpp) on the local executor: one
// forked worker process per run, at most --jobs at once. A fork per run keeps the runs isolated
// (a diverging or crashing run cannot take the others down) without relying on the in-process
// loop being reentrant.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "scv/common/config.hpp"
#include "scv/common/json.hpp"
#include "scv/hil/campaign.hpp"
#include "scv/hil/closed_loop_run.hpp"
#include "scv/hil/scenario.hpp"

namespace {

namespace fs = std::filesystem;
using scv::hil::Campaign;
using scv::hil::CampaignRun;

const char* kUsage =
    "usage: scvbench campaign CAMPAIGN.yaml --out DIR [--executor local|slurm] [--jobs N] [--limit K]\n"
    "                         [--runs-per-task N] [--sbatch-arg ARG]...\n"
    "  Runs the campaign's runs (grid x samples, random draws from its seed), only the first K with\n"
    "  --limit. Each run goes to DIR/runs/<index>/ (the run's recording plus metrics.txt); runs whose\n"
    "  summary.json exists are not redone. Writes DIR/results.csv, DIR/timing.csv, DIR/summary.json\n"
    "  and DIR/report/.\n"
    "  --executor local   N forked worker processes (default 1; the default executor)\n"
    "  --executor slurm   one Slurm job array (sbatch --array) of N-run chunks (--runs-per-task,\n"
    "                     default: two tasks per CPU of the cluster), at most N tasks at a time with\n"
    "                     --jobs; DIR must be shared with the compute nodes; --sbatch-arg passes\n"
    "                     ARG to sbatch\n"
    "  Exit: 0 every run completed, 1 some run or Slurm task failed, 2 bad input (file, key, line).\n";

const char* kTaskUsage =
    "usage: scvbench campaign-task CAMPAIGN.yaml --out DIR --task I\n"
    "  One Slurm array task of `scvbench campaign --executor slurm`: runs the runs listed on line I\n"
    "  of DIR/slurm/tasks.txt (one after the other, a forked worker each), then writes\n"
    "  DIR/slurm/task-I.status. Exit: 0 every run completed, 1 otherwise, 2 bad input.\n";

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

std::string runDir(const std::string& out, long i) { return out + "/runs/" + std::to_string(i); }
bool runDone(const std::string& out, long i) { return fs::exists(runDir(out, i) + "/summary.json"); }

std::string selfExe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("scvbench") : p.string();
}

std::string shellWord(const std::string& s) {
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

// runner run: a DDS domain of c.domains that no other campaign worker on this host holds (a lock
// in /tmp, held until this worker exits); -1 without a range.
int claimDomain(const Campaign& c) {
  if (!c.domains) return -1;
  for (;;) {
    for (int d = c.domains->first; d <= c.domains->second; ++d) {
      const std::string path = "/tmp/scvbench-campaign-slot-" + std::to_string(d) + ".lock";
      const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0666);
      if (fd < 0) continue;
      if (::flock(fd, LOCK_EX | LOCK_NB) == 0) return d;  // fd stays open: the lock lives until exit
      ::close(fd);
    }
    ::usleep(50 * 1000);
  }
}

// runner run: `scvbench run BASE --set ... --out DIR --quiet [--domain D]`, its output to
// DIR.log; its exit code (-1 when it could not be started or was killed).
int runDdsBench(const Campaign& c, const CampaignRun& run, const std::string& dir, std::string& error) {
  const int domain = claimDomain(c);
  std::vector<std::string> argv = {selfExe(), "run", c.base};
  for (const auto& s : run.sets()) {
    argv.push_back("--set");
    argv.push_back(s);
  }
  argv.insert(argv.end(), {"--out", dir, "--quiet"});
  if (domain >= 0) argv.insert(argv.end(), {"--domain", std::to_string(domain)});
  const std::string log = dir + ".log";
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
    }
    std::vector<char*> cargv;
    for (auto& a : argv) cargv.push_back(a.data());
    cargv.push_back(nullptr);
    ::execv(cargv[0], cargv.data());
    std::_Exit(127);
  }
  if (pid < 0) {
    error = "fork failed";
    return -1;
  }
  int st = 0;
  while (::waitpid(pid, &st, 0) < 0 && errno == EINTR) {
  }
  std::error_code ec;
  fs::create_directories(dir, ec);
  fs::rename(log, dir + "/run.log", ec);
  if (!WIFEXITED(st)) {
    error = "scvbench run was killed by signal " + std::to_string(WTERMSIG(st));
    return -1;
  }
  if (WEXITSTATUS(st) != 0)
    error = "scvbench run exited " + std::to_string(WEXITSTATUS(st)) + " (see run.log)" +
            (domain >= 0 ? ", domain " + std::to_string(domain) : "");
  return WEXITSTATUS(st);
}

// Child: one run into DIR/runs/<i>.tmp, then renamed, so that a run directory with summary.json is
// always a finished run (a killed campaign leaves only .tmp directories, redone next time).
[[noreturn]] void runChild(const Campaign& c, const CampaignRun& run, const std::string& out) {
  const std::string final_dir = runDir(out, run.index), tmp = final_dir + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::remove(tmp + ".log", ec);  // runner run's log of a killed earlier attempt
  const auto t0 = std::chrono::steady_clock::now();
  std::string status = "failed", error, run_verdict = "failed";
  std::map<std::string, std::optional<double>> metrics;
  try {
    bool ran = false;
    if (c.runner == "run") {
      ran = runDdsBench(c, run, tmp, error) == 0;
    } else {
      fs::create_directories(tmp, ec);
      const scv::hil::Scenario s = scv::hil::loadScenario(c.base, run.sets());
      const scv::hil::ClosedLoopResult r = scv::hil::runClosedLoop(s, tmp);
      ran = r.completed && r.summary_error.empty();
      error = r.completed ? r.summary_error : r.error;
    }
    if (fs::exists(tmp + "/summary.json")) {
      bool completed = false;
      metrics = scv::hil::campaignMetricsFromSummary(tmp + "/summary.json", &run_verdict, &completed);
      if (run_verdict.empty()) run_verdict = "failed";
      if (ran && completed) status = "completed";
    }
  } catch (const std::exception& e) {
    status = "error";
    error = e.what();
  }
  fs::create_directories(tmp, ec);
  if (c.keep == "summary")
    for (const auto& e : fs::directory_iterator(tmp, ec)) {
      const std::string n = e.path().filename().string();
      if (n != "summary.json" && n != "scenario.resolved.yaml" && n != "run.log") fs::remove_all(e.path(), ec);
    }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  {
    std::ofstream m(tmp + "/metrics.txt");
    m << "status=" << status << "\n";
    m << "run_verdict=" << run_verdict << "\n";
    for (const auto& n : scv::hil::campaignMetricNames()) {
      auto it = metrics.find(n);
      m << n << "=" << (it != metrics.end() && it->second ? scv::hil::formatNumber(*it->second) : "") << "\n";
    }
    m << "wall_s=" << scv::hil::formatNumber(wall) << "\n";
    std::string one_line = error;
    std::replace(one_line.begin(), one_line.end(), '\n', ' ');
    m << "error=" << one_line << "\n";
  }
  if (!fs::exists(tmp + "/summary.json")) std::ofstream(tmp + "/summary.json") << "{\"completed\": false}\n";
  fs::remove_all(final_dir, ec);
  fs::rename(tmp, final_dir, ec);
  std::_Exit(ec ? 1 : 0);
}

std::map<std::string, std::string> readMetrics(const std::string& dir) {
  std::map<std::string, std::string> m;
  std::ifstream in(dir + "/metrics.txt");
  std::string line;
  while (std::getline(in, line)) {
    auto eq = line.find('=');
    if (eq != std::string::npos) m[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return m;
}

std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char ch : s) q += (ch == '"') ? std::string("\"\"") : std::string(1, ch);
  return q + "\"";
}

std::optional<long> parseCount(const std::string& s) {
  try {
    std::size_t pos = 0;
    long v = std::stol(s, &pos);
    if (pos == s.size() && v >= 0) return v;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

class Progress {
 public:
  Progress(std::size_t total, std::size_t skipped) : total_(total), skipped_(skipped), tty_(isatty(STDERR_FILENO)) {}
  void update(std::size_t done_now) {
    if (!tty_) return;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    const double rate = el > 0 ? done_now / el : 0.0;
    const double eta = rate > 0 ? (total_ - skipped_ - done_now) / rate : 0.0;
    char buf[160];
    std::snprintf(buf, sizeof buf, "\rcampaign: %zu/%zu runs, %.2f runs/s, ETA %.0f s   ", skipped_ + done_now, total_,
                  rate, eta);
    std::cerr << buf << std::flush;
  }
  ~Progress() {
    if (tty_) std::cerr << "\n";
  }

 private:
  std::size_t total_, skipped_;
  bool tty_;
  std::chrono::steady_clock::time_point t0_ = std::chrono::steady_clock::now();
};

// Forked workers, at most `jobs` at a time; returns the number of runs finished now. Stops starting
// runs on g_stop.
std::size_t executeLocal(const Campaign& c, const std::vector<const CampaignRun*>& todo, const std::string& out,
                         long jobs, Progress* progress) {
  std::size_t next = 0, done = 0, running = 0;
  while ((next < todo.size() && !g_stop) || running > 0) {
    while (!g_stop && next < todo.size() && running < static_cast<std::size_t>(jobs)) {
      std::cout.flush();
      std::cerr.flush();
      const pid_t pid = fork();
      if (pid == 0) {
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        runChild(c, *todo[next], out);
      }
      if (pid < 0) {
        std::cerr << "scvbench campaign: fork failed\n";
        g_stop = 1;
        break;
      }
      ++next;
      ++running;
    }
    int st = 0;
    if (running == 0) break;
    if (waitpid(-1, &st, 0) > 0) {
      --running;
      ++done;
      if (progress) progress->update(done);
    }
  }
  return done;
}

int runShell(const std::string& cmd, std::string& output) {
  output.clear();
  FILE* p = ::popen(cmd.c_str(), "r");
  if (!p) return -1;
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) output += buf;
  const int st = ::pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

bool onPath(const std::string& prog) {
  std::string o;
  return runShell("command -v " + prog + " >/dev/null 2>&1", o) == 0;
}

struct SlurmOptions {
  std::optional<long> jobs;  // max array tasks at a time (%N)
  long runs_per_task = 0;    // 0: automatic
  std::vector<std::string> sbatch_args;
};

// The runs of `todo` as one Slurm job array: DIR/slurm/tasks.txt (line I: the runs of task I),
// DIR/slurm/job.sh (`scvbench campaign-task ... --task $SLURM_ARRAY_TASK_ID`), task I's output in
// DIR/slurm/task-I.out and, when it finished, DIR/slurm/task-I.status. Polls squeue until the job
// has left the queue; Ctrl-C cancels it (scancel). Returns the number of tasks that did not
// finish (each named on stderr), or -1 when the job could not be submitted.
long executeSlurm(const Campaign& c, const std::vector<const CampaignRun*>& todo, const std::string& out,
                  const SlurmOptions& o, Progress* progress) {
  for (const char* prog : {"sbatch", "squeue", "scancel"})
    if (!onPath(prog)) {
      std::cerr << "scvbench campaign: --executor slurm: '" << prog
                << "' not found on PATH (install slurm-wlm, and point SLURM_CONF at the cluster's slurm.conf)\n";
      return -1;
    }
  const std::string abs_out = fs::absolute(out).lexically_normal().string();
  const std::string abs_file = fs::absolute(c.file).lexically_normal().string();
  const std::string sdir = abs_out + "/slurm";
  std::error_code ec;
  fs::create_directories(sdir, ec);
  for (const auto& e : fs::directory_iterator(sdir, ec))
    if (e.path().filename().string().rfind("task-", 0) == 0) fs::remove(e.path(), ec);
  const std::size_t n = todo.size();
  // Automatic chunks: two waves of tasks over the cluster's CPUs (sinfo's total), since a task
  // costs ~1 s of scheduling (docs/performance.md); 64 tasks when sinfo cannot tell.
  std::size_t auto_tasks = 64;
  {
    std::string cpus;
    if (runShell("sinfo -h -o %C 2>/dev/null", cpus) == 0) {
      const auto slash = cpus.rfind('/');
      if (slash != std::string::npos) {
        const long total = std::atol(cpus.c_str() + slash + 1);
        if (total > 0) auto_tasks = static_cast<std::size_t>(2 * total);
      }
    }
  }
  std::size_t per = o.runs_per_task > 0 ? static_cast<std::size_t>(o.runs_per_task) : (n + auto_tasks - 1) / auto_tasks;
  per = std::max<std::size_t>(per, 1);
  const std::size_t tasks = (n + per - 1) / per;
  {
    std::ofstream t(sdir + "/tasks.txt");
    for (std::size_t k = 0; k < tasks; ++k) {
      for (std::size_t i = k * per; i < std::min(n, (k + 1) * per); ++i)
        t << (i == k * per ? "" : " ") << todo[i]->index;
      t << "\n";
    }
    std::ofstream j(sdir + "/job.sh");
    j << "#!/bin/sh\n# written by scvbench campaign --executor slurm: one array task of the campaign\n"
      << "exec " << shellWord(selfExe()) << " campaign-task " << shellWord(abs_file) << " --out " << shellWord(abs_out)
      << " --task \"$SLURM_ARRAY_TASK_ID\"\n";
  }
  fs::permissions(sdir + "/job.sh", fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read, ec);
  std::string cmd = "sbatch --parsable --job-name=scv-campaign --ntasks=1 --cpus-per-task=1 --array=0-" +
                    std::to_string(tasks - 1) + (o.jobs ? "%" + std::to_string(*o.jobs) : std::string()) +
                    " --output=" + shellWord(sdir + "/task-%a.out") + " --chdir=" + shellWord(abs_out);
  for (const auto& a : o.sbatch_args) cmd += " " + shellWord(a);
  cmd += " " + shellWord(sdir + "/job.sh") + " 2>&1";
  std::string reply;
  const int rc = runShell(cmd, reply);
  const std::string job = reply.substr(0, reply.find_first_of(";\n"));
  if (rc != 0 || job.empty() || job.find_first_not_of("0123456789") != std::string::npos) {
    std::cerr << "scvbench campaign: sbatch failed (exit " << rc << "): " << reply;
    return -1;
  }
  std::cerr << "scvbench campaign: slurm job " << job << ", " << tasks << " array tasks of up to " << per << " runs\n";
  std::ofstream(sdir + "/job_id") << job << "\n";
  bool cancelled = false;
  long polls_since_cancel = 0;
  for (;;) {
    // stopped and squeue still cannot tell (slurmctld gone?): give up after 10 s; the tasks that
    // did not report are named below
    if (cancelled && ++polls_since_cancel > 40) break;
    ::usleep(250 * 1000);
    if (g_stop && !cancelled) {
      std::string ignored;
      runShell("scancel " + job + " 2>&1", ignored);
      cancelled = true;
    }
    std::string q;
    const int qrc = runShell("squeue -h -j " + job + " -o %i 2>/dev/null", q);
    if (progress) {
      std::size_t done = 0;
      for (const CampaignRun* r : todo) done += runDone(out, r->index);
      progress->update(done);
    }
    if (qrc == 0 && q.find_first_not_of(" \n") == std::string::npos) break;
    if (qrc != 0) {
      // squeue refuses a job id it has forgotten (the job ended); anything else is retried
      std::string again;
      if (runShell("squeue -h -j " + job + " -o %i 2>&1", again) != 0 &&
          again.find("Invalid job id") != std::string::npos)
        break;
    }
  }
  long failed = 0;
  for (std::size_t k = 0; k < tasks; ++k) {
    const std::string st = sdir + "/task-" + std::to_string(k) + ".status";
    std::ifstream in(st);
    std::string line;
    std::getline(in, line);
    if (line.rfind("exit=0", 0) == 0) continue;
    if (++failed <= 10)
      std::cerr << "scvbench campaign: slurm job " << job << " task " << k << " "
                << (line.empty() ? std::string("did not finish (cancelled, killed or never started)") : line)
                << "; its output: " << sdir << "/task-" << k << ".out\n";
  }
  if (failed > 10) std::cerr << "scvbench campaign: ... and " << failed - 10 << " more failed tasks\n";
  return failed;
}

// Gathers, in run order, from the run directories (the only state: a resumed campaign writes the
// same files as an uninterrupted one): results.csv, timing.csv, summary.json, report/.
struct Counts {
  long done = 0, completed = 0, passed = 0;
};

Counts gather(const Campaign& c, const std::vector<CampaignRun>& runs, const std::string& out) {
  const auto& names = scv::hil::campaignMetricNames();
  std::ofstream res(out + "/results.csv"), tim(out + "/timing.csv");
  res << "index";
  for (const auto& [k, v] : runs.empty() ? std::vector<std::pair<std::string, std::string>>{} : runs[0].params)
    res << "," << csvField(k);
  for (const auto& n : names) res << "," << n;
  res << ",status,run_verdict,verdict\n";
  tim << "index,wall_s\n";
  Counts k;
  std::map<std::string, std::vector<double>> values;
  std::vector<scv::hil::CampaignRow> rows;
  for (const auto& r : runs) {
    const std::string d = runDir(out, r.index);
    if (!fs::exists(d + "/summary.json")) continue;
    auto m = readMetrics(d);
    ++k.done;
    scv::hil::CampaignRow row;
    row.index = r.index;
    res << r.index;
    for (const auto& [key, v] : r.params) res << "," << csvField(v);
    for (const auto& n : names) {
      res << "," << m[n];
      row.metrics[n] = std::nullopt;
      if (!m[n].empty()) {
        row.metrics[n] = std::stod(m[n]);
        values[n].push_back(*row.metrics[n]);
      }
    }
    row.status = m["status"].empty() ? "failed" : m["status"];
    row.run_verdict = m["run_verdict"];
    const bool completed = row.status == "completed";
    row.pass = completed && scv::hil::campaignPasses(c, row.metrics);
    k.completed += completed;
    k.passed += row.pass;
    res << "," << row.status << "," << row.run_verdict << "," << (row.pass ? "pass" : "fail") << "\n";
    tim << r.index << "," << m["wall_s"] << "\n";
    rows.push_back(std::move(row));
  }
  const auto [lo, hi] = scv::hil::wilsonInterval(k.passed, k.done);
  std::ofstream js(out + "/summary.json");
  js << "{\n  \"campaign\": " << scv::common::jsonEscape(c.file) << ",\n  \"runs\": " << runs.size()
     << ",\n  \"done\": " << k.done << ",\n  \"completed\": " << k.completed
     << ",\n  \"failed\": " << (k.done - k.completed) << ",\n  \"passed\": " << k.passed
     << ",\n  \"pass_rate\": " << (k.done ? scv::hil::formatNumber(static_cast<double>(k.passed) / k.done) : "null")
     << ",\n  \"pass_rate_wilson95\": [" << scv::hil::formatNumber(lo) << ", " << scv::hil::formatNumber(hi)
     << "],\n  \"metrics\": {";
  bool first = true;
  for (const auto& n : names) {
    auto v = values[n];
    js << (first ? "\n" : ",\n") << "    \"" << n << "\": ";
    first = false;
    if (v.empty()) {
      js << "null";
      continue;
    }
    std::sort(v.begin(), v.end());
    const std::size_t cnt = v.size();
    const double med = cnt % 2 ? v[cnt / 2] : 0.5 * (v[cnt / 2 - 1] + v[cnt / 2]);
    js << "{\"n\": " << cnt << ", \"min\": " << scv::hil::formatNumber(v.front())
       << ", \"median\": " << scv::hil::formatNumber(med) << ", \"max\": " << scv::hil::formatNumber(v.back()) << "}";
  }
  js << "\n  }\n}\n";
  scv::hil::writeCampaignReport(c, runs, rows, out, selfExe());
  return k;
}

int runCampaignCommand(const std::vector<std::string>& args) {
  std::optional<std::string> file, out, executor;
  std::optional<long> jobs, limit, runs_per_task;
  std::vector<std::string> sbatch_args;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
    if (a == "--out" || a == "--jobs" || a == "--limit" || a == "--executor" || a == "--runs-per-task" ||
        a == "--sbatch-arg") {
      if (i + 1 >= args.size()) {
        std::cerr << "scvbench campaign: missing value after " << a << "\n" << kUsage;
        return scv::cli::kExitBadInput;
      }
      const std::string v = args[++i];
      if (a == "--out") {
        if (scv::cli::emptyOutDir("campaign", v)) return scv::cli::kExitBadInput;
        out = v;
        continue;
      }
      if (a == "--executor") {
        if (v != "local" && v != "slurm") {
          std::cerr << "scvbench campaign: --executor: unknown executor '" << v << "' (expected local or slurm)\n";
          return scv::cli::kExitBadInput;
        }
        executor = v;
        continue;
      }
      if (a == "--sbatch-arg") {
        sbatch_args.push_back(v);
        continue;
      }
      auto n = parseCount(v);
      const bool positive = a != "--limit";
      if (!n || (positive && *n < 1)) {
        std::cerr << "scvbench campaign: " << a << ": expected an integer " << (positive ? ">= 1" : ">= 0") << ", got '"
                  << v << "'\n";
        return scv::cli::kExitBadInput;
      }
      (a == "--jobs" ? jobs : a == "--limit" ? limit : runs_per_task) = *n;
    } else if (!a.empty() && a[0] != '-' && !file) {
      file = a;
    } else {
      std::cerr << "scvbench campaign: unexpected argument '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    }
  }
  if (!file || !out) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }

  Campaign c;
  try {
    c = scv::hil::loadCampaign(*file);
  } catch (const scv::common::ConfigError& e) {
    std::cerr << "scvbench campaign: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  const std::string exec = executor.value_or(c.executor);
  if (exec == "local" && (runs_per_task || !sbatch_args.empty())) {
    std::cerr << "scvbench campaign: --runs-per-task and --sbatch-arg need --executor slurm\n";
    return scv::cli::kExitBadInput;
  }
  if (c.domains && exec == "local" && jobs.value_or(1) > c.domains->second - c.domains->first + 1) {
    std::cerr << "scvbench campaign: --jobs " << *jobs << " needs as many DDS domains, but " << c.file
              << " key 'domains' gives " << (c.domains->second - c.domains->first + 1) << "\n";
    return scv::cli::kExitBadInput;
  }
  std::vector<CampaignRun> runs = scv::hil::expandCampaign(c);
  if (limit && static_cast<std::size_t>(*limit) < runs.size()) runs.resize(static_cast<std::size_t>(*limit));
  std::error_code ec;
  fs::create_directories(*out + "/runs", ec);
  if (ec) {
    std::cerr << "scvbench campaign: cannot create " << *out << "/runs: " << ec.message() << "\n";
    return scv::cli::kExitFailed;
  }

  std::vector<const CampaignRun*> todo;
  for (const auto& r : runs)
    if (!runDone(*out, r.index)) todo.push_back(&r);
  const std::size_t skipped = runs.size() - todo.size();

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  long failed_tasks = 0;
  {
    Progress progress(runs.size(), skipped);
    if (exec == "slurm") {
      if (!todo.empty()) {
        SlurmOptions so;
        so.jobs = jobs;
        so.runs_per_task = runs_per_task.value_or(c.runs_per_task);
        so.sbatch_args = c.sbatch_args;
        so.sbatch_args.insert(so.sbatch_args.end(), sbatch_args.begin(), sbatch_args.end());
        failed_tasks = executeSlurm(c, todo, *out, so, &progress);
        if (failed_tasks < 0) return scv::cli::kExitFailed;
      }
    } else {
      executeLocal(c, todo, *out, jobs.value_or(1), &progress);
    }
  }
  std::size_t done_now = 0;
  for (const CampaignRun* r : todo) done_now += runDone(*out, r->index);

  const Counts k = gather(c, runs, *out);
  std::cout << "campaign " << c.file << ": " << runs.size() << " runs, " << skipped << " already done, " << done_now
            << " run now, " << k.passed << " passed; results in " << *out << "\n";
  if (k.done < static_cast<long>(runs.size()))
    std::cerr << "scvbench campaign: " << runs.size() - k.done << " runs not done (a re-invocation runs them)\n";
  if (g_stop || failed_tasks > 0) return scv::cli::kExitFailed;
  return k.completed == k.done && k.done == static_cast<long>(runs.size()) ? scv::cli::kExitOk : scv::cli::kExitFailed;
}

int runCampaignTaskCommand(const std::vector<std::string>& args) {
  std::optional<std::string> file, out;
  std::optional<long> task;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kTaskUsage;
      return scv::cli::kExitOk;
    }
    if ((a == "--out" || a == "--task") && i + 1 < args.size()) {
      const std::string v = args[++i];
      if (a == "--out") {
        out = v;
      } else if (!(task = parseCount(v))) {
        std::cerr << "scvbench campaign-task: --task: expected an integer >= 0, got '" << v << "'\n";
        return scv::cli::kExitBadInput;
      }
    } else if (!a.empty() && a[0] != '-' && !file) {
      file = a;
    } else {
      std::cerr << "scvbench campaign-task: unexpected argument '" << a << "'\n" << kTaskUsage;
      return scv::cli::kExitBadInput;
    }
  }
  if (!file || !out || !task) {
    std::cerr << kTaskUsage;
    return scv::cli::kExitBadInput;
  }
  Campaign c;
  try {
    c = scv::hil::loadCampaign(*file);
  } catch (const scv::common::ConfigError& e) {
    std::cerr << "scvbench campaign-task: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  const std::vector<CampaignRun> runs = scv::hil::expandCampaign(c);
  std::ifstream in(*out + "/slurm/tasks.txt");
  std::string line;
  for (long k = 0; k <= *task; ++k)
    if (!std::getline(in, line)) {
      std::cerr << "scvbench campaign-task: " << *out << "/slurm/tasks.txt has no line for task " << *task << "\n";
      return scv::cli::kExitBadInput;
    }
  std::vector<const CampaignRun*> todo;
  std::istringstream ls(line);
  for (long idx; ls >> idx;) {
    if (idx < 0 || static_cast<std::size_t>(idx) >= runs.size()) {
      std::cerr << "scvbench campaign-task: run " << idx << " is not in the campaign (" << runs.size() << " runs)\n";
      return scv::cli::kExitBadInput;
    }
    if (!runDone(*out, idx)) todo.push_back(&runs[static_cast<std::size_t>(idx)]);
  }
  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  executeLocal(c, todo, *out, 1, nullptr);
  long missing = 0, failed = 0;
  for (const CampaignRun* r : todo) {
    if (!runDone(*out, r->index)) {
      ++missing;
    } else if (readMetrics(runDir(*out, r->index))["status"] != "completed") {
      ++failed;
    }
  }
  // exit=0: every run of the task has its directory (a run that failed is a result, not a task failure)
  std::ofstream st(*out + "/slurm/task-" + std::to_string(*task) + ".status");
  st << "exit=" << (missing || g_stop ? 1 : 0) << " runs=" << todo.size() << " not_done=" << missing
     << " failed_runs=" << failed << "\n";
  st.close();
  if (!st) {
    std::cerr << "scvbench campaign-task: cannot write " << *out << "/slurm/task-" << *task << ".status\n";
    return scv::cli::kExitFailed;
  }
  return missing || g_stop ? scv::cli::kExitFailed : scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("campaign", "runs a campaign (grid and Monte Carlo sweeps), locally or on Slurm",
                     &runCampaignCommand);
SCV_REGISTER_COMMAND("campaign-task", "one Slurm array task of a campaign (used by campaign --executor slurm)",
                     &runCampaignTaskCommand);
