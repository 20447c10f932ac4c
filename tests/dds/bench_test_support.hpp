// Helpers of the DDS bench integration tests (tests/dds/test_*_integration.cpp and the tests other
// areas add next to them): run `scvbench` in the foreground or the background, read what a run left
// in its run directory (CSV recordings, summary.json), and find the bench processes and Fast DDS
// shared-memory segments a run may have left behind.
//
// Each test file keeps its own root for run directories (testRunsRoot("<area>")) so that two test
// executables running in parallel under ctest -j never share a directory.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace scv::test {

namespace fs = std::filesystem;

// Where the build put the binaries and where the scenarios are (compile definitions of scv_add_gtest).
inline const fs::path kBinDir = SCV_BIN_DIR;
inline const fs::path kScenarioDir = fs::path(SCV_CONFIG_DIR) / "scenarios";

// <build>/test-runs/<area>: the run directories of one test file.
inline fs::path testRunsRoot(const std::string& area) { return kBinDir.parent_path() / "test-runs" / area; }

// root/name, removed if a previous run left it; its parent exists.
inline fs::path freshDir(const fs::path& root, const std::string& name) {
  const fs::path d = root / name;
  fs::remove_all(d);
  fs::create_directories(d.parent_path());
  return d;
}

// The whole file ("" if it does not exist).
inline std::string readFile(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Starts `scvbench args...` in the background: stderr to err_file, stdout to out_file if given
// (else inherited); `prefix` runs it through another program (e.g. ip netns exec HOST). Returns its
// pid; waitExit() collects it.
inline pid_t startScvbench(const std::vector<std::string>& args, const fs::path& err_file,
                           const fs::path& out_file = {}, const std::vector<std::string>& prefix = {}) {
  const pid_t pid = fork();
  if (pid == 0) {
    if (FILE* f = std::fopen(err_file.c_str(), "w")) dup2(fileno(f), STDERR_FILENO);
    if (!out_file.empty())
      if (FILE* o = std::fopen(out_file.c_str(), "w")) dup2(fileno(o), STDOUT_FILENO);
    std::vector<std::string> all = prefix;
    all.push_back((kBinDir / "scvbench").string());
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

// Exit code of a child, 128 + signal number if a signal ended it.
inline int waitExit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

struct ProcResult {
  int code = -1;
  std::string err;  // what it wrote to stderr
  std::string out;  // what it wrote to stdout
};

// Runs `scvbench args...` to its end; stderr is kept in err_file, stdout in err_file + ".out".
inline ProcResult scvbench(const std::vector<std::string>& args, const fs::path& err_file) {
  const fs::path out_file = err_file.string() + ".out";
  ProcResult p;
  p.code = waitExit(startScvbench(args, err_file, out_file));
  p.err = readFile(err_file);
  p.out = readFile(out_file);
  return p;
}

// `scvbench run <scenario> --out <out> --domain <domain> --quiet <extra...>`; stderr in <out>.err.
inline ProcResult runScenario(const fs::path& scenario, const fs::path& out, int domain,
                              const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"run",      scenario.string(),      "--out",  out.string(),
                                   "--domain", std::to_string(domain), "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return scvbench(args, out.string() + ".err");
}

// {"--set", a, "--set", b, ...}
inline std::vector<std::string> setArgs(const std::vector<std::string>& sets) {
  std::vector<std::string> args;
  for (const auto& s : sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  return args;
}

// root/<name>.yaml: step.yaml with a faults: list appended (step.yaml has none).
inline fs::path scenarioWithFaults(const fs::path& root, const std::string& name, const std::string& faults_yaml) {
  fs::create_directories(root);
  const fs::path p = root / (name + ".yaml");
  std::ofstream(p) << readFile(kScenarioDir / "step.yaml") << "\nfaults:\n" << faults_yaml;
  return p;
}

// ---- recordings ----

using CsvRows = std::vector<std::vector<std::string>>;

// All rows of a recorded topic, header first; cells are not unquoted (the recorder writes none).
inline CsvRows readCsv(const fs::path& p) {
  CsvRows rows;
  std::ifstream f(p);
  std::string line;
  while (std::getline(f, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) cells.push_back(c);
    rows.push_back(cells);
  }
  return rows;
}

// Index of a header cell; a test failure if there is none.
inline size_t column(const std::vector<std::string>& header, const std::string& name) {
  for (size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return i;
  ADD_FAILURE() << "no column " << name;
  return 0;
}

// A recorded number ("nan" included: from_chars reads it); a test failure if it is none.
inline double num(const std::string& s) {
  double v = 0;
  auto r = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_EQ(r.ec, std::errc()) << s;
  return v;
}

// Data rows by their `tick` column: tick -> the first row stamped with it (a duplicated sample
// repeats its tick; a dropped one leaves its tick out).
inline std::map<long, std::vector<std::string>> rowsByTick(const CsvRows& csv) {
  std::map<long, std::vector<std::string>> m;
  const size_t tick = column(csv[0], "tick");
  for (size_t i = 1; i < csv.size(); ++i) m.emplace(std::lround(num(csv[i][tick])), csv[i]);
  return m;
}

// Rows of a recorded topic (header first) whose t_s is in [from, to).
inline CsvRows rowsIn(const CsvRows& csv, double from, double to) {
  CsvRows r;
  const size_t tc = column(csv[0], "t_s");
  for (size_t i = 1; i < csv.size(); ++i) {
    const double t = num(csv[i][tc]);
    if (t >= from - 1e-9 && t < to - 1e-9) r.push_back(csv[i]);
  }
  return r;
}

// Waits until a recording has at least `rows` data rows (false on timeout).
inline bool waitRows(const fs::path& csv, size_t rows, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (readCsv(csv).size() >= rows + 1) return true;  // + the header
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// ---- summary.json ----

// The value of the first "key": in json (summary.json puts one key per line): a scalar as written
// ("null", a number, "\"text\"", "true"), or an array up to its first ']'. "<missing>" if absent.
inline std::string jsonField(const std::string& json, const std::string& key) {
  auto pos = json.find("\"" + key + "\":");
  if (pos == std::string::npos) return "<missing>";
  pos = json.find(':', pos) + 1;
  while (pos < json.size() && (json[pos] == ' ' || json[pos] == '\n')) ++pos;
  if (pos < json.size() && json[pos] == '[') return json.substr(pos, json.find(']', pos) - pos + 1);
  return json.substr(pos, json.find_first_of(",\n}", pos) - pos);
}

// The summary's entry of fault `id` in "faults" (text from its "id" to the next entry; "" if none);
// read its fields with jsonField.
inline std::string faultEntry(const std::string& summary, const std::string& id) {
  const auto faults = summary.find("\"faults\":");
  if (faults == std::string::npos) return "";
  const auto pos = summary.find("\"id\": \"" + id + "\"", faults);
  if (pos == std::string::npos) return "";
  const auto next = summary.find("\"id\": \"", pos + 1);
  return summary.substr(pos, next == std::string::npos ? std::string::npos : next - pos);
}

// ---- what a run leaves behind ----

// Bench processes still running that belong to a run ("pid: command line"; their command line
// names its run dir). Zombies are not counted: they hold nothing.
inline std::vector<std::string> processesOf(const fs::path& run_dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator("/proc")) {
    const std::string pid = e.path().filename().string();
    if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
    std::string cmd = readFile(e.path() / "cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    const std::string stat = readFile(e.path() / "stat");
    const bool zombie = stat.find(") Z ") != std::string::npos;
    // the run directory as a whole path component: "out/realtime" must not match a concurrent
    // test's "out/realtime-priority"
    const std::string dir = run_dir.string();
    bool mentions = false;
    for (auto at = cmd.find(dir); at != std::string::npos && !mentions; at = cmd.find(dir, at + 1)) {
      const std::size_t end = at + dir.size();
      mentions = end == cmd.size() || cmd[end] == '/' || cmd[end] == ' ';
    }
    if (!zombie && mentions) found.push_back(pid + ": " + cmd);
  }
  return found;
}

// pid of the run's process running `binary` (e.g. "scv-mpc"), -1 if none.
inline pid_t pidOfService(const fs::path& run_dir, const std::string& binary) {
  for (const auto& p : processesOf(run_dir)) {
    const auto sp = p.find(": ");
    if (p.find("/" + binary + " ", sp) != std::string::npos) return std::stoi(p.substr(0, sp));
  }
  return -1;
}

// Names in /dev/shm now.
inline std::set<std::string> devShm() {
  std::set<std::string> s;
  for (const auto& e : fs::directory_iterator("/dev/shm")) s.insert(e.path().filename().string());
  return s;
}

// Fast DDS segments and semaphores in /dev/shm that were not in `before`.
inline std::vector<std::string> newFastDdsShm(const std::set<std::string>& before) {
  std::vector<std::string> out;
  for (const auto& n : devShm())
    if (!before.count(n) && (n.find("fastrtps") != std::string::npos ||
                             n.find("fast_datasharing") != std::string::npos || n.find("sem.") == 0))
      out.push_back(n);
  return out;
}

}  // namespace scv::test
