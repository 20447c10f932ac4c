// scvbench campaign: a campaign file's runs (scv/hil/campaign.hpp) on the local executor: one
// forked worker process per run, at most --jobs at once. A fork per run keeps the runs isolated
// (a diverging or crashing run cannot take the others down) without relying on the in-process
// loop being reentrant.
#include <sys/wait.h>
#include <unistd.h>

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
    "usage: scvbench campaign CAMPAIGN.yaml --out DIR [--jobs N] [--limit K]\n"
    "  Runs the campaign's runs (grid x samples, random draws from its seed) with the local\n"
    "  executor: N worker processes (default 1), only the first K runs with --limit. Each run goes\n"
    "  to DIR/runs/<index>/ (the closed-loop recording plus metrics.txt); runs whose summary.json\n"
    "  exists are not redone. Writes DIR/results.csv, DIR/timing.csv and DIR/summary.json.\n"
    "  Exit: 0 every run completed, 1 some run failed, 2 bad input (file, key and line named).\n";

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

std::string runDir(const std::string& out, long i) { return out + "/runs/" + std::to_string(i); }

// Child: one run into DIR/runs/<i>.tmp, then renamed, so that a run directory with summary.json is
// always a finished run (a killed campaign leaves only .tmp directories, redone next time).
[[noreturn]] void runChild(const Campaign& c, const CampaignRun& run, const std::string& out) {
  const std::string final_dir = runDir(out, run.index), tmp = final_dir + ".tmp";
  std::error_code ec;
  fs::remove_all(tmp, ec);
  fs::create_directories(tmp, ec);
  const auto t0 = std::chrono::steady_clock::now();
  std::string status = "failed", error, run_verdict = "failed";
  std::map<std::string, std::optional<double>> metrics;
  try {
    const scv::hil::Scenario s = scv::hil::loadScenario(c.base, run.sets());
    const scv::hil::ClosedLoopResult r = scv::hil::runClosedLoop(s, tmp);
    metrics = scv::hil::campaignMetrics(r.summary);
    run_verdict = r.verdict;
    if (r.completed && r.summary_error.empty()) status = "completed";
    error = r.completed ? r.summary_error : r.error;
  } catch (const std::exception& e) {
    status = "error";
    error = e.what();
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

int runCampaignCommand(const std::vector<std::string>& args) {
  std::optional<std::string> file, out;
  long jobs = 1;
  std::optional<long> limit;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
    if (a == "--out" || a == "--jobs" || a == "--limit") {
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
      auto n = parseCount(v);
      if (!n || (a == "--jobs" && *n < 1)) {
        std::cerr << "scvbench campaign: " << a << ": expected an integer " << (a == "--jobs" ? ">= 1" : ">= 0")
                  << ", got '" << v << "'\n";
        return scv::cli::kExitBadInput;
      }
      (a == "--jobs" ? jobs : limit.emplace()) = *n;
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
    if (!fs::exists(runDir(*out, r.index) + "/summary.json")) todo.push_back(&r);
  const std::size_t skipped = runs.size() - todo.size();

  std::signal(SIGINT, onSignal);
  std::signal(SIGTERM, onSignal);
  const bool tty = isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  std::size_t next = 0, done = 0, running = 0;
  while ((next < todo.size() && !g_stop) || running > 0) {
    while (!g_stop && next < todo.size() && running < static_cast<std::size_t>(jobs)) {
      std::cout.flush();
      std::cerr.flush();
      const pid_t pid = fork();
      if (pid == 0) {
        std::signal(SIGINT, SIG_DFL);
        std::signal(SIGTERM, SIG_DFL);
        runChild(c, *todo[next], *out);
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
      if (tty) {
        const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double rate = el > 0 ? done / el : 0.0;
        const double eta = rate > 0 ? (todo.size() - done) / rate : 0.0;
        char buf[160];
        std::snprintf(buf, sizeof buf, "\rcampaign: %zu/%zu runs, %.2f runs/s, ETA %.0f s   ", skipped + done,
                      runs.size(), rate, eta);
        std::cerr << buf << std::flush;
      }
    }
  }
  if (tty) std::cerr << "\n";

  // Gather, in run order, from the run directories (the only state: a resumed campaign writes the
  // same files as an uninterrupted one).
  const auto& names = scv::hil::campaignMetricNames();
  std::ofstream res(*out + "/results.csv"), tim(*out + "/timing.csv");
  res << "index";
  for (const auto& [k, v] : runs.empty() ? std::vector<std::pair<std::string, std::string>>{} : runs[0].params)
    res << "," << csvField(k);
  for (const auto& n : names) res << "," << n;
  res << ",status,run_verdict,verdict\n";
  tim << "index,wall_s\n";
  long n_done = 0, n_completed = 0, n_passed = 0;
  std::map<std::string, std::vector<double>> values;
  for (const auto& r : runs) {
    const std::string d = runDir(*out, r.index);
    if (!fs::exists(d + "/summary.json")) continue;
    auto m = readMetrics(d);
    ++n_done;
    std::map<std::string, std::optional<double>> mv;
    res << r.index;
    for (const auto& [k, v] : r.params) res << "," << csvField(v);
    for (const auto& n : names) {
      res << "," << m[n];
      if (!m[n].empty()) {
        mv[n] = std::stod(m[n]);
        values[n].push_back(*mv[n]);
      }
    }
    const bool completed = m["status"] == "completed";
    const bool pass = completed && scv::hil::campaignPasses(c, mv);
    n_completed += completed;
    n_passed += pass;
    res << "," << (m["status"].empty() ? "failed" : m["status"]) << "," << m["run_verdict"] << ","
        << (pass ? "pass" : "fail") << "\n";
    tim << r.index << "," << m["wall_s"] << "\n";
  }
  const auto [lo, hi] = scv::hil::wilsonInterval(n_passed, n_done);
  std::ofstream js(*out + "/summary.json");
  js << "{\n  \"campaign\": " << scv::common::jsonEscape(c.file) << ",\n  \"runs\": " << runs.size()
     << ",\n  \"done\": " << n_done << ",\n  \"completed\": " << n_completed
     << ",\n  \"failed\": " << (n_done - n_completed) << ",\n  \"passed\": " << n_passed
     << ",\n  \"pass_rate\": " << (n_done ? scv::hil::formatNumber(static_cast<double>(n_passed) / n_done) : "null")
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
    const std::size_t k = v.size();
    const double med = k % 2 ? v[k / 2] : 0.5 * (v[k / 2 - 1] + v[k / 2]);
    js << "{\"n\": " << k << ", \"min\": " << scv::hil::formatNumber(v.front())
       << ", \"median\": " << scv::hil::formatNumber(med) << ", \"max\": " << scv::hil::formatNumber(v.back()) << "}";
  }
  js << "\n  }\n}\n";
  std::cout << "campaign " << c.file << ": " << runs.size() << " runs, " << skipped << " already done, " << done
            << " run now, " << n_passed << " passed; results in " << *out << "\n";
  if (g_stop) return scv::cli::kExitFailed;
  return n_completed == n_done && n_done == static_cast<long>(runs.size()) ? scv::cli::kExitOk : scv::cli::kExitFailed;
}

}  // namespace

SCV_REGISTER_COMMAND("campaign", "runs a campaign (grid and Monte Carlo sweeps) with the local executor",
                     &runCampaignCommand);
