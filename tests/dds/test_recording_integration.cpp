// Integration tests of the run's recordings and verdict under abnormal ends (docs/architecture.md,
// "Run directory" and "Failure handling"): the events recorded before a kill -9 of the supervisor
// are on disk, a full file system (a real tmpfs mounted as --out) fails `scvbench run` and
// `scvbench closed-loop` naming the file while every recording ends on a whole line, and a 1 s
// SIGSTOP of the mpc from outside the bench is a degraded run whose detections are listed as
// unattributed. DDS domains 140..147, run directories under build/test-runs/recording.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "bench_test_support.hpp"

namespace fs = std::filesystem;
using namespace scv::test;

namespace {

const fs::path kOutRoot = testRunsRoot("recording");

// Every line of a recording: a file that ends on a whole line (or is empty) and its lines.
std::vector<std::string> wholeLines(const fs::path& p) {
  const std::string s = readFile(p);
  EXPECT_TRUE(s.empty() || s.back() == '\n')
      << p << " ends on a torn line: ..." << s.substr(s.size() > 80 ? s.size() - 80 : 0);
  std::vector<std::string> lines;
  std::size_t at = 0;
  for (std::size_t nl; (nl = s.find('\n', at)) != std::string::npos; at = nl + 1)
    lines.push_back(s.substr(at, nl - at));
  return lines;
}

// A tmpfs of `size` mounted on `dir` for the test's lifetime (we run as root; a container that
// refuses the mount fails the test with the reason: a full disk is what is tested).
class Tmpfs {
 public:
  Tmpfs(const fs::path& dir, const std::string& size) : dir_(dir) {
    umount2(dir.c_str(), MNT_DETACH);  // a mount an aborted earlier run left
    fs::remove_all(dir);
    fs::create_directories(dir);
    if (::mount("tmpfs", dir.c_str(), "tmpfs", MS_NOSUID | MS_NODEV, ("size=" + size).c_str()) != 0)
      error_ = std::string("mount -t tmpfs -o size=") + size + " tmpfs " + dir.string() + ": " + std::strerror(errno) +
               " (this test needs root and a kernel that allows tmpfs mounts)";
  }
  ~Tmpfs() {
    if (error_.empty() && ::umount(dir_.c_str()) != 0) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  const std::string& error() const { return error_; }

 private:
  fs::path dir_;
  std::string error_;
};

// The recorded topics whose cells are all numbers or plain names (no quoted text): each line has
// the header's number of cells.
const char* kPlainCsvs[] = {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv",
                            "bench_clock.csv", "tick_ack.csv",      "timing.csv"};

// The CSVs of a run directory on a full disk: every one ends on a whole line, and the plain ones
// have whole rows only. Returns the data rows of plant_truth.csv.
size_t checkWholeLines(const fs::path& d) {
  for (const auto& e : fs::directory_iterator(d))
    if (e.path().extension() == ".csv") wholeLines(e.path());
  for (const char* f : kPlainCsvs) {
    if (!fs::exists(d / f)) continue;
    const auto lines = wholeLines(d / f);
    if (lines.empty()) continue;
    const auto cells = [](const std::string& l) { return std::count(l.begin(), l.end(), ',') + 1; };
    for (std::size_t i = 1; i < lines.size(); ++i)
      EXPECT_EQ(cells(lines[i]), cells(lines[0])) << f << " line " << i + 1 << ": " << lines[i];
  }
  const auto truth = wholeLines(d / "plant_truth.csv");
  return truth.empty() ? 0 : truth.size() - 1;
}

// The summary of a run that filled its disk: failed, naming a file of the run and the error. The
// file it names holds fewer rows than the run's 3750 ticks, in whole lines.
void expectFailedNamingTheFile(const fs::path& d, const std::string& summary) {
  EXPECT_EQ(jsonField(summary, "verdict"), "\"failed\"") << summary;
  EXPECT_EQ(jsonField(summary, "completed"), "false") << summary;
  const std::string failure = jsonField(summary, "failure");
  const std::string prefix = "cannot record " + d.string() + "/";
  const auto at = failure.find(prefix);
  ASSERT_NE(at, std::string::npos) << failure;
  EXPECT_NE(failure.find(": No space left on device"), std::string::npos) << failure;
  const fs::path named =
      d / failure.substr(at + prefix.size(), failure.find(':', at + prefix.size()) - at - prefix.size());
  ASSERT_TRUE(fs::is_regular_file(named)) << named;
  EXPECT_LT(wholeLines(named).size(), 3750u + 1) << named;
}

}  // namespace

// kill -9 of the supervisor in the middle of a lockstep run: the fault's events at ticks 13 and 19
// (and the run_started before them) came within a flush interval of each other, and nothing was
// written to bench_event.csv after them; 0.5 s later (two flush intervals and more) they are on disk
// all the same, in whole lines. (Lockstep: no wall-clock detection adds an event of its own.)
TEST(RecordingKill, EventsRecordedBeforeASupervisorKillAreOnDisk) {
  const fs::path p = scenarioWithFaults(kOutRoot, "early-fault",
                                        "  - {id: early, kind: sensor.bias, target: z, start_s: 0.1, duration_s: 0.05, "
                                        "params: {offset: 0.001}}\n");
  const fs::path d = freshDir(kOutRoot, "kill9-supervisor");
  const pid_t sup =
      startScvbench({"run", p.string(), "--out", d.string(), "--domain", "140", "--set", "duration_s=30", "--quiet"},
                    kOutRoot / "kill9-supervisor.err");
  ASSERT_TRUE(waitRows(d / "plant_truth.csv", 20, std::chrono::seconds(30)))
      << readFile(kOutRoot / "kill9-supervisor.err");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  kill(sup, SIGKILL);
  EXPECT_EQ(waitExit(sup), 128 + SIGKILL);
  for (int i = 0; i < 500 && !processesOf(d).empty(); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  EXPECT_LT(readCsv(d / "plant_truth.csv").size(), 3750u) << "killed in the middle of the run";
  const auto lines = wholeLines(d / "bench_event.csv");
  ASSERT_FALSE(lines.empty());
  EXPECT_EQ(lines[0], "t_s,tick,seq,source,severity,kind,text");
  std::string all;
  for (const auto& l : lines) all += l + "\n";
  EXPECT_NE(all.find(",run_started,"), std::string::npos) << all;
  EXPECT_NE(all.find(",fault_injected,id=early "), std::string::npos) << all;
  EXPECT_NE(all.find(",fault_cleared,id=early "), std::string::npos) << all;
  EXPECT_EQ(all.find(",run_completed,"), std::string::npos) << all;
}

// A lockstep run whose recordings fill a 512 KiB tmpfs (about 400 of its 3750 ticks): it fails as
// on any failure (exit 1, every service stopped), stderr and summary.json name the file that could
// not be written and the error, and every recording ends on its last whole line.
TEST(RecordingFullDisk, LockstepRunOnAFullFileSystemFailsNamingTheFile) {
  const fs::path d = kOutRoot / "full-lockstep";
  Tmpfs tmpfs(d, "512k");
  ASSERT_EQ(tmpfs.error(), "");
  auto r = runScenario(kScenarioDir / "step.yaml", d, 141, {"--set", "duration_s=30"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot record " + d.string() + "/"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_TRUE(processesOf(d).empty());
  const std::string summary = readFile(d / "summary.json");
  ASSERT_FALSE(summary.empty()) << r.err;
  expectFailedNamingTheFile(d, summary);
  const size_t rows = checkWholeLines(d);
  EXPECT_GT(rows, 100u);
  EXPECT_LT(rows, 3750u);
  EXPECT_FALSE(fs::exists(d / ".summary-reserve"));
}

// The same in real time, where the services write their own recordings (rt_<service>.csv) too:
// whichever file fails first is named.
TEST(RecordingFullDisk, RealtimeRunOnAFullFileSystemFailsNamingTheFile) {
  const fs::path d = kOutRoot / "full-realtime";
  Tmpfs tmpfs(d, "512k");
  ASSERT_EQ(tmpfs.error(), "");
  auto r = runScenario(kScenarioDir / "step.yaml", d, 142, {"--mode", "realtime", "--set", "duration_s=30"});
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot record " + d.string() + "/"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  EXPECT_TRUE(processesOf(d).empty());
  const std::string summary = readFile(d / "summary.json");
  ASSERT_FALSE(summary.empty()) << r.err;
  expectFailedNamingTheFile(d, summary);
  EXPECT_GT(checkWholeLines(d), 100u);
  // how far it got: more than the rows kept, not the whole run
  const double ticks = num(jsonField(summary, "ticks_done"));
  EXPECT_GT(ticks, 100);
  EXPECT_LT(ticks, 30 * 125);
  EXPECT_FALSE(fs::exists(d / ".summary-reserve"));
}

// A disk too small for even the summary's reserve (16 KiB: four tmpfs pages, the resolved scenario
// and the first CSV headers take them): the run fails at its first flush, and summary.json cannot
// be written either. stderr says so, as well as why the run failed; no torn summary.json is left.
TEST(RecordingFullDisk, SummaryThatCannotBeWrittenIsReportedOnStderr) {
  const fs::path d = kOutRoot / "full-no-summary";
  Tmpfs tmpfs(d, "16k");
  ASSERT_EQ(tmpfs.error(), "");
  auto r = runScenario(kScenarioDir / "step.yaml", d, 144);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot write summary.json: " + (d / "summary.json").string() + ": No space left on device"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("FAILED: cannot record " + d.string() + "/"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(d / "summary.json"));
  EXPECT_TRUE(processesOf(d).empty());
  checkWholeLines(d);
}

// `scvbench closed-loop` writes the same CSVs through the same line writer: a full disk fails it
// the same way.
TEST(RecordingFullDisk, ClosedLoopOnAFullFileSystemFailsNamingTheFile) {
  const fs::path d = kOutRoot / "full-closed-loop";
  Tmpfs tmpfs(d, "512k");
  ASSERT_EQ(tmpfs.error(), "");
  auto r =
      scvbench({"closed-loop", (kScenarioDir / "step.yaml").string(), "--out", d.string(), "--set", "duration_s=30"},
               kOutRoot / "full-closed-loop.err");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("cannot record " + d.string() + "/"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
  const std::string summary = readFile(d / "summary.json");
  ASSERT_FALSE(summary.empty()) << r.err;
  expectFailedNamingTheFile(d, summary);
  // which files are cut short depends on the order in which their buffers reach the disk
  checkWholeLines(d);
  EXPECT_FALSE(fs::exists(d / ".summary-reserve"));
}

// The mpc stopped for 1 s from outside the bench (SIGSTOP, no fault injected) in a real-time run
// at rest: the gateway's watchdog and the command input's deadline and liveliness report it, no
// fault explains them, about 125 control steps are missing. The run completes (exit 0) but its
// verdict is degraded, with reasons naming the missing steps and those detections, which are listed
// in unattributed_detections.
TEST(RecordingVerdict, MpcStoppedForOneSecondIsDegradedWithItsDetectionsUnattributed) {
  const fs::path d = freshDir(kOutRoot, "sigstop-mpc");
  const pid_t sup =
      startScvbench({"run", (kScenarioDir / "step.yaml").string(), "--out", d.string(), "--domain", "143", "--mode",
                     "realtime", "--set", "duration_s=3", "--set", "reference.amplitude_m=0", "--quiet"},
                    kOutRoot / "sigstop-mpc.err");
  ASSERT_TRUE(waitRows(d / "plant_truth.csv", 60, std::chrono::seconds(30)));
  const pid_t mpc = pidOfService(d, "scv-mpc");
  ASSERT_GT(mpc, 0);
  kill(mpc, SIGSTOP);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  kill(mpc, SIGCONT);
  const int code = waitExit(sup);
  const std::string err = readFile(kOutRoot / "sigstop-mpc.err");
  EXPECT_EQ(code, 0) << err;
  const std::string summary = readFile(d / "summary.json");
  EXPECT_EQ(jsonField(summary, "verdict"), "\"degraded\"") << summary;
  EXPECT_EQ(jsonField(summary, "faults"), "[]");
  const long steps = std::lround(num(jsonField(summary, "control_steps")));
  EXPECT_LE(steps, 375 - 100) << "a 1 s stop misses about 125 of the 375 control steps";
  const std::string reasons = jsonField(summary, "degraded_reasons");
  EXPECT_NE(reasons.find("of 375 control steps computed"), std::string::npos) << reasons;
  for (const char* signal : {"command_timeout", "deadline_missed", "liveliness_lost"})
    EXPECT_NE(reasons.find(signal), std::string::npos) << signal << " not among the reasons: " << reasons;
  EXPECT_NE(err.find("degraded: "), std::string::npos) << err;
  // the detections themselves
  const auto at = summary.find("\"unattributed_detections\":");
  ASSERT_NE(at, std::string::npos);
  const std::string listed = summary.substr(at, summary.find("\"config\":", at) - at);
  EXPECT_NE(listed.find("\"signal\": \"command_timeout\""), std::string::npos) << listed;
  EXPECT_NE(listed.find("\"signal\": \"liveliness_lost\""), std::string::npos) << listed;
  EXPECT_NE(listed.find("\"subject\": \"mpc\""), std::string::npos) << listed;
  EXPECT_NE(listed.find("\"signal\": \"deadline_missed\""), std::string::npos) << listed;
  EXPECT_NE(listed.find("\"subject\": \"command\""), std::string::npos) << listed;
}
