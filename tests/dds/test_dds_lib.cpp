// Unit tests of the DDS helper library: lockstep barrier, tick arithmetic, CSV format, domain
// leases, process supervision, the periodic timer, and one typed round trip over DDS.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include "scv/dds/csv.hpp"
#include "scv/dds/domain_lease.hpp"
#include "scv/dds/lockstep.hpp"
#include "scv/dds/participant.hpp"
#include "scv/dds/periodic_timer.hpp"
#include "scv/dds/process_group.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/dds/tick_input.hpp"

namespace fs = std::filesystem;
using namespace scv::dds;

namespace {
fs::path tempDir(const std::string& name) {
  fs::path p = fs::temp_directory_path() / ("scv-dds-test-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}
std::string readFile(const fs::path& p) {
  std::ifstream f(p);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
}  // namespace

TEST(TickBarrier, CompletesOnlyWhenEveryServiceAnswered) {
  TickBarrier b({"plant", "sensor", "mpc", "gateway"});
  b.begin(0);
  b.ack("sensor", 0);
  b.ack("plant", 0);
  b.ack("mpc", 0);
  EXPECT_FALSE(b.complete());
  EXPECT_EQ(b.missing(), std::vector<std::string>{"gateway"});
  b.ack("gateway", 0);
  EXPECT_TRUE(b.complete());
  b.begin(1);
  EXPECT_FALSE(b.complete());
  EXPECT_EQ(b.missing().size(), 4u);
}

TEST(TickBarrier, KeepsEarlyAcksOfTheNextTick) {
  TickBarrier b({"a", "b"});
  b.begin(0);
  b.ack("a", 0);
  b.ack("a", 1);  // a is fast: it already answered the next tick
  b.ack("b", 0);
  ASSERT_TRUE(b.complete());
  b.begin(1);
  EXPECT_EQ(b.missing(), std::vector<std::string>{"b"});
}

TEST(TickBarrier, RejectsLostReorderedDuplicateAndUnknownAcks) {
  TickBarrier b({"a", "b"});
  b.begin(0);
  EXPECT_THROW(b.ack("c", 0), ProtocolError);
  b.ack("a", 0);
  EXPECT_THROW(b.ack("a", 0), ProtocolError);  // duplicate
  EXPECT_THROW(b.ack("b", 2), ProtocolError);  // two ahead: tick 1 was lost
  EXPECT_THROW(b.begin(1), ProtocolError);     // tick 0 incomplete
  b.ack("b", 0);
  EXPECT_THROW(b.begin(2), ProtocolError);  // ticks must follow each other
  b.begin(1);
  EXPECT_THROW(b.ack("a", 0), ProtocolError);  // an ack of a finished tick
}

// Lockstep delivery of a data topic that carries 0, 1 or several samples per tick (comm faults):
// a tick is complete for a reader once the writer's mark of it arrived and every sample it counts.
TEST(TopicTickGate, TickIsCompleteWithItsMarkAndEverySampleItCounts) {
  TopicTickGate g("command");
  EXPECT_FALSE(g.complete(0));
  EXPECT_FALSE(g.missing(0).has_value());
  g.onSample();                 // the sample may arrive before its mark (another topic)
  EXPECT_FALSE(g.complete(0));  // no mark yet
  g.onMark(0, 1);
  EXPECT_TRUE(g.complete(0));
  g.onMark(1, 1);  // tick 1 brought nothing (dropped or delayed): complete at once
  EXPECT_TRUE(g.complete(1));
  g.onMark(2, 4);  // three at once (delayed ones released, or a duplicate)
  EXPECT_EQ(g.missing(2), std::optional<uint64_t>(3));
  g.onSample();
  g.onSample();
  EXPECT_FALSE(g.complete(2));
  g.onSample();
  EXPECT_TRUE(g.complete(2));
  EXPECT_EQ(g.taken(), 4u);
  EXPECT_EQ(g.lastMarkedTick(), 2);
}

TEST(TopicTickGate, MarksGoingBackInTickOrCountAreAProtocolError) {
  TopicTickGate g("truth");
  g.onMark(0, 1);
  g.onMark(1, 2);
  EXPECT_THROW(g.onMark(1, 2), ProtocolError);  // the same tick twice
  EXPECT_THROW(g.onMark(0, 2), ProtocolError);  // an older tick
  EXPECT_THROW(g.onMark(2, 1), ProtocolError);  // fewer samples published than before
  g.onMark(3, 2);                               // the same count again: tick 3 brought nothing
  EXPECT_FALSE(g.complete(3));                  // two counted, none taken
}

TEST(Lockstep, TickTimeIsComputedNotAccumulated) {
  const double dt = 0.008;
  double acc = 0.0;
  for (int k = 0; k < 1000; ++k) acc += dt;
  EXPECT_NE(acc, 1000 * dt);  // accumulation drifts in binary
  EXPECT_EQ(tickTime(1000, dt), 1000 * dt);
  EXPECT_EQ(tickCount(1.0, 0.008), 125);  // 1.0 / 0.008 = 124.99999999999999
  EXPECT_EQ(tickCount(2.0, 0.004), 500);
  EXPECT_THROW(tickCount(1.0, 0.0), ProtocolError);
}

TEST(Csv, NumbersRoundTripExactly) {
  for (double v : {0.1, 1.0 / 3.0, -2.5e-300, 6.02214076e23, 0.0, -0.0, 1e-7, 123456789.125}) {
    std::string s;
    appendNumber(s, v);
    double back = 0;
    auto r = std::from_chars(s.data(), s.data() + s.size(), back);
    ASSERT_EQ(r.ec, std::errc()) << s;
    EXPECT_EQ(std::signbit(back), std::signbit(v));
    EXPECT_EQ(back, v) << s;
  }
  std::string s;
  appendNumber(s, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(s, "nan");
}

TEST(Csv, TextFieldsAreQuotedOnlyWhenNeeded) {
  std::string s;
  appendText(s, "plain");
  s += '|';
  appendText(s, "a,b \"c\"");
  EXPECT_EQ(s, "plain|\"a,b \"\"c\"\"\"");
}

TEST(Csv, HeaderHasUnitsAndRowMatchesIt) {
  PlantTruth p;
  p.header().t_s(0.016);
  p.header().tick(2);
  p.header().seq(2);
  p.header().source("plant");
  p.z_m(0.25);
  p.contact(1);
  std::string row;
  csvRow(row, p);
  EXPECT_EQ(std::string(csvHeader<PlantTruth>()).substr(0, 24), "t_s,tick,seq,source,z_m,");
  EXPECT_EQ(row, "0.016,2,2,plant,0.25,0,0,0,0,1,0,0,0");
  auto count = [](const std::string& s) { return std::count(s.begin(), s.end(), ','); };
  EXPECT_EQ(count(row), count(csvHeader<PlantTruth>()));
  ControlCommand c;
  std::string crow;
  csvRow(crow, c);
  EXPECT_EQ(count(crow), count(csvHeader<ControlCommand>()));
  // the wall-clock solve time is not part of the deterministic command file
  EXPECT_EQ(std::string(csvHeader<ControlCommand>()).find("solve_time"), std::string::npos);
  SensorSample ss;
  std::string srow;
  csvRow(srow, ss);
  EXPECT_EQ(count(srow), count(csvHeader<SensorSample>()));
  ActuatorState as;
  std::string arow;
  csvRow(arow, as);
  EXPECT_EQ(count(arow), count(csvHeader<ActuatorState>()));
}

TEST(CsvFile, WritesHeaderAndLinesAndFlushesOnClose) {
  auto dir = tempDir("csvfile");
  {
    CsvFile f((dir / "x.csv").string(), "a_s,b_m", std::chrono::hours(1));
    f.writeLine("1,2");
    f.writeLine("3,4");
    EXPECT_EQ(f.lines(), 2u);
    // flush interval not reached: only the header is guaranteed on disk before flush()
    f.flush();
    EXPECT_EQ(readFile(dir / "x.csv"), "a_s,b_m\n1,2\n3,4\n");
    f.writeLine("5,6");
  }
  EXPECT_EQ(readFile(dir / "x.csv"), "a_s,b_m\n1,2\n3,4\n5,6\n");
  EXPECT_THROW(CsvFile("/nonexistent-dir/x.csv", "a"), std::runtime_error);
  fs::remove_all(dir);
}

TEST(DomainLease, ExplicitIdIsExclusiveUntilReleased) {
  auto dir = tempDir("lease");
  {
    auto a = DomainLease::acquire(150, dir.string());
    EXPECT_EQ(a.id(), 150);
    EXPECT_THROW(DomainLease::acquire(150, dir.string()), DomainBusy);
  }
  EXPECT_NO_THROW(DomainLease::acquire(150, dir.string()));
  EXPECT_THROW(DomainLease::acquire(233, dir.string()), std::invalid_argument);
  EXPECT_THROW(DomainLease::acquire(-1, dir.string()), std::invalid_argument);
  fs::remove_all(dir);
}

TEST(DomainLease, AutoPicksDistinctFreeIds) {
  auto dir = tempDir("lease-auto");
  auto a = DomainLease::acquire(std::nullopt, dir.string());
  auto b = DomainLease::acquire(std::nullopt, dir.string());
  EXPECT_EQ(a.id(), DomainLease::kAutoFirst);
  EXPECT_EQ(b.id(), DomainLease::kAutoFirst + 1);
  EXPECT_THROW(DomainLease::acquire(a.id(), dir.string()), DomainBusy);
  fs::remove_all(dir);
}

TEST(DomainLease, LockOfAKilledHolderIsReleased) {
  auto dir = tempDir("lease-kill");
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  pid_t pid = fork();
  if (pid == 0) {
    auto l = DomainLease::acquire(160, dir.string());
    char c = 'x';
    (void)!write(ready[1], &c, 1);
    pause();
    _exit(0);
  }
  char c;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  EXPECT_THROW(DomainLease::acquire(160, dir.string()), DomainBusy);
  kill(pid, SIGKILL);
  waitpid(pid, nullptr, 0);
  EXPECT_NO_THROW(DomainLease::acquire(160, dir.string()));
  fs::remove_all(dir);
}

TEST(ProcessGroup, ReportsExitCodesAndSignals) {
  ProcessGroup g;
  g.spawn("ok", {"/bin/sh", "-c", "exit 0"});
  g.spawn("fails", {"/bin/sh", "-c", "exit 3"});
  g.spawn("sleeper", {"/bin/sleep", "30"});
  std::vector<ChildExit> ended;
  for (int i = 0; i < 200 && ended.size() < 2; ++i) {
    auto e = g.poll();
    ended.insert(ended.end(), e.begin(), e.end());
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  ASSERT_EQ(ended.size(), 2u);
  for (const auto& e : ended) {
    if (e.name == "ok") {
      EXPECT_TRUE(e.ok());
    }
    if (e.name == "fails") {
      EXPECT_TRUE(e.exited);
      EXPECT_EQ(e.code, 3);
    }
  }
  EXPECT_EQ(g.running(), std::vector<std::string>{"sleeper"});
  g.signal("sleeper", SIGKILL);
  auto rest = g.stop(std::chrono::milliseconds(1000));
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_FALSE(rest[0].exited);
  EXPECT_EQ(rest[0].signal, SIGKILL);
  EXPECT_NE(rest[0].describe().find("signal 9"), std::string::npos);
}

// A child gets stdin, its log and what inheritFd() names; nothing else the parent has open, not a
// file opened without O_CLOEXEC nor a socket (Fast DDS opens its sockets so).
TEST(ProcessGroup, ChildInheritsOnlyTheDescriptorsPassedOnPurpose) {
  auto dir = tempDir("fds");
  const int leaked_file = ::open((dir / "leaked.txt").c_str(), O_WRONLY | O_CREAT, 0644);
  const int leaked_socket = ::socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(leaked_file, 0);
  ASSERT_GE(leaked_socket, 0);
  auto lease = DomainLease::acquire(161, dir.string());
  ProcessGroup g;
  g.inheritFd(lease.fd());
  // ls lists its own descriptors ("N -> target"), the directory it reads among them
  g.spawn("lister", {"/bin/ls", "-l", "/proc/self/fd/"}, (dir / "fds.log").string());
  for (int i = 0; i < 300 && !g.running().empty(); ++i) {
    g.poll();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::ifstream in(dir / "fds.log");
  std::set<int> fds;
  std::string lock_target;
  for (std::string line; std::getline(in, line);) {
    const size_t arrow = line.find(" -> ");
    if (arrow == std::string::npos) continue;  // "total 0"
    const size_t name = line.rfind(' ', arrow - 1) + 1;
    const int fd = std::stoi(line.substr(name, arrow - name));
    const std::string target = line.substr(arrow + 4);
    EXPECT_EQ(target.find("leaked.txt"), std::string::npos) << line;
    EXPECT_EQ(target.find("socket:"), std::string::npos) << line;
    if (fd == lease.fd()) lock_target = target;
    if (fd > 2 && fd != lease.fd() && target.find("/proc/") == std::string::npos)  // the glob's own directory
      ADD_FAILURE() << "inherited: " << line;
    fds.insert(fd);
  }
  EXPECT_TRUE(fds.count(1) && fds.count(2));
  EXPECT_NE(lock_target.find("scvbench-domain-161.lock"), std::string::npos) << lock_target;
  ::close(leaked_file);
  ::close(leaked_socket);
  fs::remove_all(dir);
}

// The lock is the open file description's: a child holding the lease's descriptor keeps the id
// taken after the lease's owner has closed it, until the child ends.
TEST(DomainLease, ChildHoldingTheDescriptorKeepsTheIdTaken) {
  auto dir = tempDir("lease-child");
  ProcessGroup g;
  {
    auto lease = DomainLease::acquire(162, dir.string());
    g.inheritFd(lease.fd());
    g.spawn("holder", {"/bin/sleep", "30"});
  }
  EXPECT_THROW(DomainLease::acquire(162, dir.string()), DomainBusy);
  g.stop(std::chrono::milliseconds(100));
  EXPECT_NO_THROW(DomainLease::acquire(162, dir.string()));
  fs::remove_all(dir);
}

TEST(ProcessGroup, StopEscalatesToSigkillAndChildrenShareOneGroup) {
  ProcessGroup g;
  pid_t a = g.spawn("ignores-term", {"/bin/sh", "-c", "trap '' TERM; sleep 30 & wait; sleep 30"});
  pid_t b = g.spawn("sleeper", {"/bin/sleep", "30"});
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(getpgid(a), g.pgid());
  EXPECT_EQ(getpgid(b), g.pgid());
  EXPECT_NE(g.pgid(), getpgrp());
  auto t0 = std::chrono::steady_clock::now();
  auto ended = g.stop(std::chrono::milliseconds(300));
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(3));
  EXPECT_EQ(ended.size(), 2u);
  EXPECT_TRUE(g.running().empty());
  // Nothing is left in the group, grandchildren included (those are reaped by init, so allow a moment).
  bool group_gone = false;
  for (int i = 0; i < 200 && !group_gone; ++i) {
    group_gone = kill(-g.pgid(), 0) != 0;
    if (!group_gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(group_gone);
}

TEST(ProcessGroup, ChildrenDieWithTheSupervisor) {
  // A stand-in supervisor starts a child and is then SIGKILLed: PR_SET_PDEATHSIG must take the child.
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  pid_t sup = fork();
  if (sup == 0) {
    close(fds[0]);
    ProcessGroup g;
    pid_t child = g.spawn("sleeper", {"/bin/sleep", "30"});
    (void)!write(fds[1], &child, sizeof child);
    pause();
    _exit(0);
  }
  close(fds[1]);
  pid_t child = 0;
  ASSERT_EQ(read(fds[0], &child, sizeof child), (ssize_t)sizeof child);
  kill(sup, SIGKILL);
  waitpid(sup, nullptr, 0);
  bool gone = false;
  for (int i = 0; i < 200 && !gone; ++i) {
    gone = kill(child, 0) != 0;  // the child is reparented and reaped by init once killed
    if (!gone) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_TRUE(gone);
}

TEST(ProcessGroup, MissingBinaryIsAnError) {
  ProcessGroup g;
  EXPECT_THROW(g.spawn("nope", {"/nonexistent/scv-nothing"}), std::runtime_error);
}

TEST(PeriodicTimer, WakesOnAbsoluteDeadlinesAndCountsMisses) {
  // 20 ms: a wake-up late by a few ms (a loaded machine under SCHED_OTHER) is not a miss
  const int64_t T = 20'000'000;
  const int64_t epoch = monotonicNowNs() + 20'000'000;
  PeriodicTimer timer(T, epoch);
  EXPECT_EQ(timer.waitNext(), 0);
  EXPECT_GE(monotonicNowNs(), epoch);
  EXPECT_EQ(timer.waitNext(), 1);
  EXPECT_GE(monotonicNowNs(), epoch + T);
  EXPECT_EQ(timer.deadlineMisses(), 0u);
  // overrun period 1 by ~3 periods: one miss, and the missed periods are skipped
  sleepUntilNs(timer.startOf(1) + 3 * T + T / 2);
  int64_t k = timer.waitNext();
  EXPECT_EQ(timer.deadlineMisses(), 1u);
  EXPECT_EQ(k, 5);
  EXPECT_EQ(timer.elapsedPeriods(), 4);
  EXPECT_GE(monotonicNowNs(), timer.startOf(5));
}

TEST(ServiceArgs, ParsesAndRejects) {
  const char* ok[] = {"x", "--scenario", "s.yaml", "--domain", "17", "--mode", "realtime", "--run-dir", "/tmp/r"};
  auto a = parseServiceArgs(9, const_cast<char**>(ok));
  EXPECT_EQ(a.scenario, "s.yaml");
  EXPECT_EQ(a.domain, 17);
  EXPECT_EQ(a.mode, Mode::kRealtime);
  EXPECT_EQ(a.run_dir, "/tmp/r");
  const char* bad_domain[] = {"x", "--scenario", "s", "--domain", "300"};
  EXPECT_THROW(parseServiceArgs(5, const_cast<char**>(bad_domain)), std::invalid_argument);
  const char* bad_mode[] = {"x", "--scenario", "s", "--domain", "1", "--mode", "fast"};
  EXPECT_THROW(parseServiceArgs(7, const_cast<char**>(bad_mode)), std::invalid_argument);
  const char* missing[] = {"x", "--domain", "1"};
  EXPECT_THROW(parseServiceArgs(3, const_cast<char**>(missing)), std::invalid_argument);
  const char* unknown[] = {"x", "--scenario", "s", "--domain", "1", "--fast"};
  EXPECT_THROW(parseServiceArgs(6, const_cast<char**>(unknown)), std::invalid_argument);
  EXPECT_EQ(a.resume_tick, -1) << "a normal start";
  const char* resume[] = {"x", "--scenario", "s", "--domain", "1", "--resume", "38:37:25"};
  auto b = parseServiceArgs(7, const_cast<char**>(resume));
  EXPECT_EQ(b.resume_tick, 38);
  EXPECT_EQ(b.resume_input_count, 37u);
  EXPECT_EQ(b.resume_output_count, 25u);
  for (const char* bad : {"38:37", "0:1:2", "-3:1:2", "38:-1:2", "38:1:2x", "a:b:c", ""}) {
    const char* argv[] = {"x", "--scenario", "s", "--domain", "1", "--resume", bad};
    EXPECT_THROW(parseServiceArgs(7, const_cast<char**>(argv)), std::invalid_argument) << bad;
  }
}

// One typed sample over DDS on the loopback-only profile: seq/source are stamped, values arrive intact.
// The data topics' DEADLINE: the XML profiles' 20 ms (the shipped 8 ms tick) without the scenario's
// periods; with them kDeadlinePeriods (2.5) publishing periods of each topic, offered by the writers
// and requested by the deadline readers alike (a reader requesting less than its writer offers
// would not match): truth, sensor and actuator per bench tick, command per control period.
TEST(DataDeadline, FollowsTheScenarioPeriodsOrTheProfile) {
  Participant plain(202, "test-plain");
  plain.requestInputDeadlines();
  EXPECT_NEAR(plain.makeWriter<SensorSample>()->offeredDeadlineS(), 0.020, 1e-12);
  auto plain_reader = plain.makeReader<SensorSample>();
  plain_reader->start();
  EXPECT_NEAR(plain_reader->requestedDeadlineS(), 0.020, 1e-12);

  Participant scenario(202, "test-scenario");
  scenario.setDataPeriods({0.004, 0.012});  // tick 4 ms, control period 12 ms
  scenario.requestInputDeadlines();
  EXPECT_NEAR(scenario.makeWriter<PlantTruth>()->offeredDeadlineS(), 0.010, 1e-12);
  EXPECT_NEAR(scenario.makeWriter<SensorSample>()->offeredDeadlineS(), 0.010, 1e-12);
  EXPECT_NEAR(scenario.makeWriter<ActuatorState>()->offeredDeadlineS(), 0.010, 1e-12);
  EXPECT_NEAR(scenario.makeWriter<ControlCommand>()->offeredDeadlineS(), 0.030, 1e-12);
  auto sensor_in = scenario.makeReader<SensorSample>();
  auto command_in = scenario.makeReader<ControlCommand>();
  sensor_in->start();
  command_in->start();
  EXPECT_NEAR(sensor_in->requestedDeadlineS(), 0.010, 1e-12);
  EXPECT_NEAR(command_in->requestedDeadlineS(), 0.030, 1e-12);

  // lockstep readers request none (virtual time pauses between ticks), whatever the periods
  Participant lockstep(202, "test-lockstep");
  lockstep.setDataPeriods({0.004, 0.012});
  auto lockstep_in = lockstep.makeReader<SensorSample>();
  lockstep_in->start();
  EXPECT_GT(lockstep_in->requestedDeadlineS(), 1e6);
}

TEST(DdsRoundTrip, ReliableSampleArrivesStampedAndNothingInDevShm) {
  auto before = std::distance(fs::directory_iterator("/dev/shm"), fs::directory_iterator{});
  {
    Participant pub(201, "test-pub");
    Participant sub(201, "test-sub");
    auto reader = sub.makeReader<SensorSample>();
    reader->start();
    auto writer = pub.makeWriter<SensorSample>();
    ASSERT_TRUE(writer->waitMatched(1, std::chrono::seconds(5)));
    ASSERT_TRUE(reader->waitMatched(1, std::chrono::seconds(5)));
    for (int k = 0; k < 3; ++k) {
      SensorSample s;
      s.header().t_s(0.008 * k);
      s.header().tick(k);
      s.value({1.0 * k, 0.5, -0.25, std::numeric_limits<double>::quiet_NaN()});
      s.valid({true, true, true, false});
      ASSERT_TRUE(writer->publish(s));
    }
    for (int k = 0; k < 3; ++k) {
      auto s = reader->waitNext(std::chrono::seconds(5));
      ASSERT_TRUE(s.has_value());
      EXPECT_EQ(s->header().seq(), static_cast<uint64_t>(k));
      EXPECT_EQ(s->header().tick(), k);
      EXPECT_EQ(std::string(s->header().source().c_str()), "test-pub");
      EXPECT_EQ(s->value()[0], 1.0 * k);
      EXPECT_TRUE(std::isnan(s->value()[3]));
      EXPECT_FALSE(s->valid()[3]);
    }
    auto after_open = std::distance(fs::directory_iterator("/dev/shm"), fs::directory_iterator{});
    EXPECT_EQ(after_open, before) << "the QoS profile must keep Fast DDS out of /dev/shm";
  }
}

// TickInput over DDS: the writer publishes tick 0 with one sample, tick 1 with none, tick 2 with
// three; the reader gets exactly those per tick. The mark rides on a tick's last sample; a tick
// without one ends with a TopicMark (another DDS topic, so it may overtake earlier samples: the
// count keeps the reader waiting for them).
// Real time: the mpc waits after its wake-up for the current tick's sensor sample (its writer woke
// 0.1 T earlier, the hop may not be done). takeAllAwaiting returns as soon as a sample of that tick
// is in, with everything that arrived before it, and returns what there is at the deadline if it
// never comes (an earlier tick's sample: the caller then computes on the newest it has).
TEST(TickInputRealtime, TakeAllAwaitingWaitsForTheTickUpToTheDeadline) {
  Participant pub(203, "test-pub");
  Participant sub(203, "test-sub");
  TickInput<SensorSample> in(sub, "sensor");
  in.start();
  auto data = pub.makeWriter<SensorSample>();
  ASSERT_TRUE(data->waitMatched(1, std::chrono::seconds(5)));
  auto publishTick = [&](int64_t k) {
    SensorSample s;
    s.header().tick(k);
    ASSERT_TRUE(data->publish(s));
  };
  publishTick(4);
  using Clock = std::chrono::steady_clock;
  // tick 5 is published 50 ms from now: the call returns with it (and tick 4's), well before 5 s
  std::thread late([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    publishTick(5);
  });
  const auto t0 = Clock::now();
  const auto got = in.takeAllAwaiting(5, t0 + std::chrono::seconds(5));
  const double waited_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  late.join();
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].sample.header().tick(), 4);
  EXPECT_EQ(got[1].sample.header().tick(), 5);
  EXPECT_GE(waited_ms, 40.0);
  EXPECT_LT(waited_ms, 4000.0);
  // tick 6 never comes: an earlier tick's sample is returned at the deadline, not before it
  publishTick(5);
  const auto t1 = Clock::now();
  const auto stale = in.takeAllAwaiting(6, t1 + std::chrono::milliseconds(60));
  const double stale_ms = std::chrono::duration<double, std::milli>(Clock::now() - t1).count();
  EXPECT_GE(stale_ms, 55.0);
  ASSERT_EQ(stale.size(), 1u);
  EXPECT_EQ(stale[0].sample.header().tick(), 5);
  EXPECT_TRUE(in.takeAll().empty());
}

TEST(TickInputRoundTrip, ReaderGetsTheSamplesEachMarkCounts) {
  Participant pub(180, "test-pub");
  Participant sub(180, "test-sub");
  TickInput<ControlCommand> in(sub, "command");
  in.start();
  auto data = pub.makeWriter<ControlCommand>();
  auto marks = pub.makeWriter<TopicMark>(topicMarkName("command"));
  ASSERT_TRUE(data->waitMatched(1, std::chrono::seconds(5)));
  ASSERT_TRUE(marks->waitMatched(1, std::chrono::seconds(5)));
  uint64_t written = 0;
  auto tick = [&](int64_t k, int n) {
    for (int i = 0; i < n; ++i) {
      ControlCommand c;
      c.header().tick(k);
      c.header().mark_tick(i + 1 == n ? k : -1);
      c.header().mark_published(i + 1 == n ? written + 1 : 0);
      c.step(10 * k + i);
      ASSERT_TRUE(data->publish(c));
      ++written;
    }
    if (n > 0) return;
    TopicMark m;
    m.header().tick(k);
    m.topic("command");
    m.published(written);
    ASSERT_TRUE(marks->publish(m));
    TopicMark other = m;  // a mark of another topic is not this reader's
    other.topic("sensor");
    other.published(written + 7);
    ASSERT_TRUE(marks->publish(other));
  };
  tick(0, 1);
  auto t0 = in.waitTick(0, std::chrono::seconds(5));
  ASSERT_TRUE(t0.has_value());
  ASSERT_EQ(t0->size(), 1u);
  EXPECT_EQ((*t0)[0].sample.step(), 0);
  EXPECT_FALSE((*t0)[0].from_new_writer);
  tick(1, 0);
  auto t1 = in.waitTick(1, std::chrono::seconds(5));
  ASSERT_TRUE(t1.has_value());
  EXPECT_TRUE(t1->empty());
  tick(2, 3);
  auto t2 = in.waitTick(2, std::chrono::seconds(5));
  ASSERT_TRUE(t2.has_value());
  ASSERT_EQ(t2->size(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ((*t2)[i].sample.step(), 20 + i);
  // no mark of tick 3: the wait times out
  EXPECT_FALSE(in.waitTick(3, std::chrono::milliseconds(100)).has_value());
}
