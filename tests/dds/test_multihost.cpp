// The bench across hosts (docs/deploy.md), on real network namespaces of this machine made by
// deploy/netns-hosts.sh (four "hosts" 10.77.0.1..4 on a bridge, an sshd on each): plant and
// sensor emulator on host 1, the mpc on host 2, the actuator gateway on host 3, the supervisor on
// host 4, started over ssh by the supervisor (`scvbench run --placement`). Needs root, iproute2 and
// openssh-server: without them the suite fails, naming what is missing.
//
// Domains 156..159, 170, 173..175 (one per run, reused by later tests once a run has ended); run and staging
// directories under build/test-runs/multihost. The suite runs serially: the namespaces are one machine-wide resource.
#include <signal.h>

#include <cstdio>

#include "bench_test_support.hpp"

namespace {
using namespace scv::test;

const fs::path kRoot = testRunsRoot("multihost");
const fs::path kNetns = fs::path(SCV_SOURCE_DIR) / "deploy" / "netns-hosts.sh";
const fs::path kStaging = kRoot / "remote";  // every remote host's work_dir (shared file system)
const char* kCsvs[] = {"plant_truth.csv", "sensor_sample.csv", "control_command.csv", "actuator_state.csv"};

struct Shell {
  int code = -1;
  std::string out;
};
Shell sh(const std::string& cmd) {
  Shell r;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int st = ::pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : 128;
  return r;
}
Shell netns(const std::string& args) { return sh(kNetns.string() + " " + args); }

// `scvbench args...` on host i (its network namespace), in the background; stdout to err_file.out.
pid_t startOnHost(int host, const std::vector<std::string>& args, const fs::path& err_file) {
  return startScvbench(args, err_file, err_file.string() + ".out",
                       {"/usr/sbin/ip", "netns", "exec", "scvh" + std::to_string(host)});
}

// The rig of config/placement/netns-4.yaml, with the staging directories under kRoot.
fs::path placementFile() {
  const fs::path p = kRoot / "placement.yaml";
  std::ofstream(p) << "supervisor: ctl\n"
                      "ssh_options: [-F, /run/scvbench-netns/ssh_config]\n"
                      "work_dir: "
                   << kStaging.string()
                   << "\n"
                      "hosts:\n"
                      "  sim: {address: 10.77.0.1, ssh: root@10.77.0.1}\n"
                      "  target: {address: 10.77.0.2, ssh: root@10.77.0.2}\n"
                      "  rig: {address: 10.77.0.3, ssh: root@10.77.0.3}\n"
                      "  ctl: {address: 10.77.0.4}\n"
                      "services: {plant: sim, sensor-emulator: sim, mpc: target, actuator-gateway: rig}\n";
  return p;
}

std::vector<std::string> runArgs(const fs::path& out, int domain, const std::vector<std::string>& sets, bool placed) {
  std::vector<std::string> a = {
      "run",    (kScenarioDir / "hil-step.yaml").string(), "--out", out.string(), "--domain", std::to_string(domain),
      "--quiet"};
  for (const auto& s : setArgs(sets)) a.push_back(s);
  if (placed) a.insert(a.end(), {"--placement", placementFile().string()});
  return a;
}

// A placed run, its supervisor on host 4, to its end.
ProcResult placedRun(const fs::path& out, int domain, const std::vector<std::string>& sets) {
  ProcResult r;
  const fs::path err = out.string() + ".err";
  r.code = waitExit(startOnHost(4, runArgs(out, domain, sets, true), err));
  r.err = readFile(err);
  return r;
}

// Processes of this suite still running on any host: every one of them names kRoot (the run
// directory or a host's staging directory) on its command line.
std::vector<std::string> leftovers() { return processesOf(kRoot); }
bool noLeftoversWithin(std::chrono::milliseconds t) {
  const auto end = std::chrono::steady_clock::now() + t;
  while (!leftovers().empty()) {
    if (std::chrono::steady_clock::now() > end) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return true;
}

void expectSameRecordings(const fs::path& a, const fs::path& b) {
  for (const char* f : kCsvs) {
    const std::string fa = readFile(a / f);
    ASSERT_FALSE(fa.empty()) << a / f;
    EXPECT_TRUE(fa == readFile(b / f)) << f << " differs between " << a << " and " << b;
  }
}

class Multihost : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    fs::create_directories(kRoot);
    const Shell up = netns("up 4");
    setup_error_ = up.code == 0 ? "" : "deploy/netns-hosts.sh up 4 failed: " + up.out;
  }
  static void TearDownTestSuite() { netns("down"); }
  void SetUp() override {
    ASSERT_TRUE(setup_error_.empty()) << setup_error_ << "(this suite needs root, iproute2 and openssh-server)";
  }
  void TearDown() override {
    EXPECT_TRUE(noLeftoversWithin(std::chrono::seconds(5))) << "left running:\n"
                                                            << [] {
                                                                 std::string s;
                                                                 for (const auto& p : leftovers()) s += "  " + p + "\n";
                                                                 return s;
                                                               }();
  }
  static std::string setup_error_;
};
std::string Multihost::setup_error_;

TEST_F(Multihost, LockstepOnFourHostsIsByteIdenticalToOneHost) {
  int domain = 156;
  for (const std::string controller : {"baseline", "lmi-fcv"}) {
    const fs::path local = freshDir(kRoot, "lockstep-local-" + controller);
    const fs::path placed = freshDir(kRoot, "lockstep-placed-" + controller);
    const std::vector<std::string> sets = {"mpc.controller=" + controller};
    const ProcResult l = scvbench(runArgs(local, domain++, sets, false), local.string() + ".err");
    ASSERT_EQ(l.code, 0) << l.err;
    const ProcResult p = placedRun(placed, domain++, sets);
    ASSERT_EQ(p.code, 0) << p.err;
    expectSameRecordings(local, placed);
    EXPECT_EQ(jsonField(readFile(placed / "summary.json"), "settling_time_s"),
              jsonField(readFile(local / "summary.json"), "settling_time_s"));
    // every service's log came back (through its ssh), the staging directories are gone
    for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"})
      EXPECT_TRUE(fs::exists(placed / "logs" / (std::string(s) + ".log"))) << s;
    EXPECT_TRUE(!fs::exists(kStaging) || fs::is_empty(kStaging)) << "staging left in " << kStaging;
  }
}

TEST_F(Multihost, SecuredBenchOnFourHostsIsByteIdenticalToOneHostUnsecured) {
  const fs::path keys = kRoot / "keys";
  fs::remove_all(keys);
  const ProcResult init = scvbench({"security", "init", keys.string()}, kRoot / "keys.err");
  ASSERT_EQ(init.code, 0) << init.err;
  const fs::path local = freshDir(kRoot, "sec-local");
  ASSERT_EQ(scvbench(runArgs(local, 174, {"mpc.controller=baseline"}, false), local.string() + ".err").code, 0);
  // every host gets its own services' identities only (docs/security.md); the run authenticates there
  const fs::path placed = freshDir(kRoot, "sec-placed");
  const ProcResult p = placedRun(placed, 175, {"mpc.controller=baseline", "bench.security.dir=" + keys.string()});
  ASSERT_EQ(p.code, 0) << p.err;
  expectSameRecordings(local, placed);
  EXPECT_FALSE(fs::exists(placed / "security")) << "the hosts' key material was fetched back";
  fs::remove_all(keys);
}

TEST_F(Multihost, DiscoveryServerAndItsBackupCarryTheBench) {
  const fs::path local = freshDir(kRoot, "ds-local");
  ASSERT_EQ(scvbench(runArgs(local, 170, {"mpc.controller=baseline"}, false), local.string() + ".err").code, 0);
  // the primary server on the supervisor's host, the backup on host 1
  const pid_t primary = startOnHost(4, {"discovery-server", "0@10.77.0.4:11811"}, kRoot / "ds-0.log");
  const pid_t backup = startOnHost(1, {"discovery-server", "1@10.77.0.1:11811"}, kRoot / "ds-1.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::vector<std::string> sets = {"mpc.controller=baseline", "bench.network.discovery=server",
                                         "bench.network.servers=[\"0@10.77.0.4:11811\", \"1@10.77.0.1:11811\"]"};
  const fs::path both = freshDir(kRoot, "ds-both");
  const ProcResult a = placedRun(both, 173, sets);
  EXPECT_EQ(a.code, 0) << a.err;
  expectSameRecordings(local, both);
  // the primary gone: the backup alone does the discovery
  ::kill(primary, SIGKILL);
  waitExit(primary);
  const fs::path backup_only = freshDir(kRoot, "ds-backup-only");
  const ProcResult b = placedRun(backup_only, 174, sets);
  EXPECT_EQ(b.code, 0) << b.err;
  expectSameRecordings(local, backup_only);
  ::kill(backup, SIGKILL);
  waitExit(backup);
  // and without any server the bench cannot start: the run fails at start-up, not silently
  const fs::path none = freshDir(kRoot, "ds-none");
  const ProcResult c = placedRun(none, 175,
                                 {"mpc.controller=baseline", "bench.network.discovery=server",
                                  "bench.network.servers=[\"0@10.77.0.4:11811\"]", "bench.startup_timeout_s=4"});
  EXPECT_EQ(c.code, 1) << c.err;
  EXPECT_NE(c.err.find("services not ready within"), std::string::npos) << c.err;
}

TEST_F(Multihost, RealTimeOnFourHostsSettlesAsOnOneHost) {
  // SCHED_FIFO as a rig runs it (root, as the tests run): at SCHED_OTHER the tests beside this one
  // (qemu) delayed samples enough to move the local run's settling by five periods
  const std::vector<std::string> sets = {"mpc.controller=baseline", "mode=realtime", "bench.realtime_priority=50"};
  const fs::path local = freshDir(kRoot, "rt-local");
  const ProcResult l = scvbench(runArgs(local, 158, sets, false), local.string() + ".err");
  ASSERT_EQ(l.code, 0) << l.err;
  const fs::path placed = freshDir(kRoot, "rt-placed");
  const ProcResult p = placedRun(placed, 159, sets);
  ASSERT_EQ(p.code, 0) << p.err;
  const std::string ls = readFile(local / "summary.json"), ps = readFile(placed / "summary.json");
  // real time is not bit-exact (sample timing); the 1 m step settles within one control period
  ASSERT_FALSE(jsonField(ps, "settling_time_s").empty()) << ps;
  EXPECT_NEAR(num(jsonField(ps, "settling_time_s")), num(jsonField(ls, "settling_time_s")), 0.0081);
  EXPECT_EQ(jsonField(ps, "deadline_misses"), "0") << ps;
  // the services' own period logs were written on their hosts and fetched back; each ran at
  // SCHED_FIFO there (a policy is not inherited over ssh: remote-exec sets it)
  for (const char* s : {"plant", "sensor-emulator", "mpc", "actuator-gateway"}) {
    EXPECT_GT(readCsv(placed / ("rt_" + std::string(s) + ".csv")).size(), 180u) << s;
    const std::string log = readFile(placed / "logs" / (std::string(s) + ".log"));
    EXPECT_NE(log.find("SCHED_FIFO priority 50"), std::string::npos) << s << ":\n" << log;
  }
}

TEST_F(Multihost, SupervisorKilledLeavesNoProcessOnAnyHost) {
  const fs::path out = freshDir(kRoot, "kill9");
  const pid_t sup = startOnHost(
      4, runArgs(out, 156, {"mpc.controller=baseline", "mode=realtime", "duration_s=60"}, true), out.string() + ".err");
  ASSERT_TRUE(waitRows(out / "control_command.csv", 50, std::chrono::seconds(40))) << readFile(out.string() + ".err");
  // every service runs on its host: a process of the run on hosts 1, 2 and 3 (their staging dirs)
  size_t remote = 0;
  for (const auto& p : leftovers()) remote += p.find(kStaging.string()) != std::string::npos;
  EXPECT_GE(remote, 4u) << "the services were not started on their hosts";
  ::kill(sup, SIGKILL);
  waitExit(sup);
  // the ssh clients die with the supervisor (PR_SET_PDEATHSIG): every remote-exec sees its stdin
  // end and kills its service at once, well within the heartbeat timeout
  EXPECT_TRUE(noLeftoversWithin(std::chrono::milliseconds(3000)));
  // the staging directories stay (nothing fetched them): the next run of that name replaces them
  fs::remove_all(kStaging);
}

TEST_F(Multihost, HostCutOffMidRunIsDetectedAndReported) {
  const fs::path out = freshDir(kRoot, "cut");
  const pid_t sup = startOnHost(
      4, runArgs(out, 157, {"mpc.controller=baseline", "mode=realtime", "duration_s=30"}, true), out.string() + ".err");
  ASSERT_TRUE(waitRows(out / "control_command.csv", 100, std::chrono::seconds(40))) << readFile(out.string() + ".err");
  const auto cut = std::chrono::steady_clock::now();
  ASSERT_EQ(netns("cut 2").code, 0);  // the mpc's host
  const int code = waitExit(sup);
  const double cut_to_end_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - cut).count();
  netns("join 2");
  EXPECT_EQ(code, 1) << readFile(out.string() + ".err");
  // the run ends on it in seconds (liveliness lease, ssh keep-alive), not at the scenario's end
  EXPECT_LT(cut_to_end_s, 15.0);
  const std::string summary = readFile(out / "summary.json");
  EXPECT_EQ(jsonField(summary, "verdict"), "\"failed\"") << summary;
  EXPECT_GT(num(jsonField(summary, "ticks_done")), 100.0) << summary;
  // the gateway went fail-safe and the lost mpc is in the ledger of detections
  EXPECT_NE(summary.find("\"signal\": \"command_timeout\""), std::string::npos) << summary;
  EXPECT_NE(summary.find("\"signal\": \"liveliness_lost\""), std::string::npos) << summary;
  const std::string events = readFile(out / "bench_event.csv");
  EXPECT_NE(events.find("fail-safe"), std::string::npos) << events;
  EXPECT_NE(events.find("run_failed"), std::string::npos) << events;
  // nothing recorded is lost: every recording ends on a whole line
  for (const char* f : kCsvs) {
    const std::string c = readFile(out / f);
    ASSERT_FALSE(c.empty()) << f;
    EXPECT_EQ(c.back(), '\n') << f;
  }
  // the mpc on the cut host hears no heartbeat and is killed there
  EXPECT_TRUE(noLeftoversWithin(std::chrono::milliseconds(3000)));
  fs::remove_all(kStaging);  // host 2's, which could not be fetched
}

TEST_F(Multihost, SupervisorsHostCutOffLeavesNoServiceOnTheOthers) {
  const fs::path out = freshDir(kRoot, "cut-supervisor");
  const pid_t sup = startOnHost(
      4, runArgs(out, 173, {"mpc.controller=baseline", "mode=realtime", "duration_s=30"}, true), out.string() + ".err");
  ASSERT_TRUE(waitRows(out / "control_command.csv", 100, std::chrono::seconds(40))) << readFile(out.string() + ".err");
  // the services and their remote-exec on hosts 1..3 (not the ssh clients on host 4)
  const auto remoteProcesses = [] {
    size_t n = 0;
    for (const auto& p : leftovers())
      n += p.find("/scv-") != std::string::npos && p.find(kStaging.string()) != std::string::npos &&
           p.find("ssh") == std::string::npos;
    return n;
  };
  ASSERT_GE(remoteProcesses(), 8u);
  ASSERT_EQ(netns("cut 4").code, 0);  // the supervisor's host: no heartbeat reaches hosts 1..3
  // remote-exec on each host kills its service after 2 s without a heartbeat; the supervisor,
  // alone, sees every service's liveliness lost and ends the run itself
  const auto t0 = std::chrono::steady_clock::now();
  while (remoteProcesses() > 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5))
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(remoteProcesses(), 0u) << "a service outlived its supervisor's link by 5 s";
  const int code = waitExit(sup);
  netns("join 4");
  EXPECT_EQ(code, 1) << readFile(out.string() + ".err");
  EXPECT_EQ(jsonField(readFile(out / "summary.json"), "verdict"), "\"failed\"");
  EXPECT_TRUE(noLeftoversWithin(std::chrono::milliseconds(3000)));
  fs::remove_all(kStaging);  // not fetched: the hosts were unreachable
}

TEST_F(Multihost, UpInjectClearAndDownWorkOnAPlacedBench) {
  const fs::path state = kRoot / "up-state.json";
  fs::remove(state);
  ::setenv("SCVBENCH_UP_STATE", state.c_str(), 1);  // inherited by every scvbench below
  const fs::path d = freshDir(kRoot, "up");
  const pid_t up = startOnHost(
      4,
      {"up", (kScenarioDir / "hil-step.yaml").string(), "--out", d.string(), "--domain", "170", "--set",
       "reference.amplitude_m=0", "--set", "mpc.controller=baseline", "--placement", placementFile().string()},
      kRoot / "up.err");
  for (int i = 0; i < 600 && !fs::exists(state); ++i) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  ASSERT_TRUE(fs::exists(state)) << readFile(kRoot / "up.err");
  // the operator on the supervisor's host: its participant uses the bench's network (state file)
  const auto inject = [&](const std::vector<std::string>& args, const std::string& name) {
    ProcResult r;
    r.code = waitExit(startOnHost(4, args, kRoot / (name + ".err")));
    r.err = readFile(kRoot / (name + ".err"));
    return r;
  };
  auto r = inject({"inject", "sensor.nan", "--target", "theta", "--id", "placed-nan"}, "inject");
  EXPECT_EQ(r.code, 0) << r.err;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  r = inject({"clear", "placed-nan"}, "clear");
  EXPECT_EQ(r.code, 0) << r.err;
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  r = inject({"down"}, "down");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(waitExit(up), 0) << readFile(kRoot / "up.err");
  ::unsetenv("SCVBENCH_UP_STATE");
  // the fault reached the sensor emulator on host 1 and is in the ledger with both ends
  const std::string e = faultEntry(readFile(d / "summary.json"), "placed-nan");
  ASSERT_FALSE(e.empty()) << readFile(d / "summary.json");
  EXPECT_NE(jsonField(e, "cleared_at_s"), "null") << e;
  const auto sensor = readCsv(d / "sensor_sample.csv");
  const size_t th = column(sensor[0], "theta_rad");
  size_t nan = 0;
  for (size_t i = 1; i < sensor.size(); ++i) nan += std::isnan(num(sensor[i][th]));
  EXPECT_GT(nan, 10u) << "no NaN theta sample recorded";
}

TEST_F(Multihost, RestartedHostIsUsedByTheNextRun) {
  const fs::path before = freshDir(kRoot, "restart-before");
  ASSERT_EQ(placedRun(before, 158, {"mpc.controller=baseline"}).code, 0);
  const Shell r = netns("restart 3");  // the gateway's host: its processes, sshd and interface gone and back
  ASSERT_EQ(r.code, 0) << r.out;
  const fs::path after = freshDir(kRoot, "restart-after");
  const ProcResult p = placedRun(after, 159, {"mpc.controller=baseline"});
  ASSERT_EQ(p.code, 0) << p.err;
  expectSameRecordings(before, after);
}

}  // namespace
