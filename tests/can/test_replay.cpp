// Replay timing with a fake clock: every frame is due at start + (t_i - t_0) / speed on the
// absolute schedule; ids, data, order and interface mapping are preserved.
#include <gtest/gtest.h>

#include "fakes.hpp"
#include "scv/can/replay.hpp"

using namespace scv::can;
using namespace scv::can::test;

namespace {
std::vector<LogEntry> sampleLog() {
  std::vector<LogEntry> log;
  const char* lines[] = {"(1700000000.999000) vcan0 110#0100000000000000", "(1700000001.007000) vcan0 210#02",
                         "(1700000001.007000) can1 710#03", "(1700000001.500250) vcan0 110#04"};
  for (const char* l : lines) log.push_back(parseLogLine(l, "t"));
  return log;
}

struct Rig {
  FakeClock clock;
  std::map<std::string, FakeBus> buses;
  Replayer make(ReplayOptions o) {
    return Replayer(
        std::move(o), [this] { return std::make_unique<Routed>(*this); }, clock);
  }
  // A socket that records into the bus named by the interface it was opened on.
  struct Routed : CanSocket {
    explicit Routed(Rig& r) : rig(r) {}
    Rig& rig;
    std::string iface;
    int open(const std::string& i) override {
      iface = i;
      rig.buses[i];
      return 0;
    }
    void close() override {}
    bool isOpen() const override { return true; }
    int send(const CanFrame& f) override {
      FakeBus& b = rig.buses[iface];
      int r = 0;
      if (!b.send_results.empty()) {
        r = b.send_results.front();
        b.send_results.pop_front();
      }
      if (r == 0) {
        b.sent.push_back(f);
        sent_at.push_back(rig.clock.t);
      }
      return r;
    }
    int receive(CanFrame&, int, RxInfo*) override { return EAGAIN; }
    std::vector<double> sent_at;
  };
};
}  // namespace

TEST(Replay, SchedulesOnTheRecordedTimelineScaledBySpeed) {
  for (double speed : {1.0, 2.0, 0.5}) {
    Rig rig;
    ReplayOptions o;
    o.default_iface = "vcan1";
    o.speed = speed;
    const double start = rig.clock.t;
    const ReplayStats st = rig.make(o).play(sampleLog());
    EXPECT_EQ(st.sent, 4u);
    EXPECT_EQ(st.late, 0u);
    ASSERT_EQ(rig.clock.sleeps_until.size(), 4u);
    const double rel[] = {0.0, 0.008, 0.008, 0.50125};
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(rig.clock.sleeps_until[i] - start, rel[i] / speed, 1e-9) << speed;
    // Everything on the default interface, in order, with ids and data intact.
    const auto& sent = rig.buses["vcan1"].sent;
    ASSERT_EQ(sent.size(), 4u);
    EXPECT_EQ(formatFrame(sent[0]), "110#0100000000000000");
    EXPECT_EQ(formatFrame(sent[1]), "210#02");
    EXPECT_EQ(formatFrame(sent[2]), "710#03");
    EXPECT_EQ(formatFrame(sent[3]), "110#04");
  }
}

TEST(Replay, MapsInterfacesAndFiltersIds) {
  Rig rig;
  ReplayOptions o;
  o.default_iface = "vcan0";
  o.iface_map["can1"] = "vcan9";
  o.only_ids = {{0x710, false}, {0x110, false}};
  const ReplayStats st = rig.make(o).play(sampleLog());
  EXPECT_EQ(st.sent, 3u);
  EXPECT_EQ(st.skipped, 1u);
  ASSERT_EQ(rig.buses["vcan0"].sent.size(), 2u);
  ASSERT_EQ(rig.buses["vcan9"].sent.size(), 1u);
  EXPECT_EQ(rig.buses["vcan9"].sent[0].id, 0x710u);
}

TEST(Replay, LateFramesGoOutAtOnceAndAreCounted) {
  // A clock that is already 20 ms past each frame's due time when the replayer looks.
  struct LateClock : FakeClock {
    void sleepUntil(double target) override { t = std::max(t, target) + 0.02; }
  } clock;
  ReplayOptions o;
  o.default_iface = "vcan0";
  FakeBus bus;
  Replayer r(
      o, [&] { return std::make_unique<FakeCanSocket>(bus); }, clock);
  const ReplayStats st = r.play(sampleLog());
  EXPECT_EQ(st.sent, 4u);
  EXPECT_EQ(st.late, 4u);
  // Due 0, 8, 8, 501.25 ms; the clock reads 20, 40, 60, 521.25 ms: the backlog of the two frames due
  // together shows as 52 ms, and the schedule is not shifted by it (the last frame is 20 ms late).
  EXPECT_NEAR(st.max_lateness_s, 0.052, 1e-9);
}

TEST(Replay, FullQueueIsRetriedBoundedThenDropped) {
  FakeClock clock;
  FakeBus bus;
  ReplayOptions o;
  o.default_iface = "vcan0";
  o.max_retries = 2;
  // Frame 1: ENOBUFS once then ok; frame 2: ENOBUFS three times (dropped); frame 3: ENETDOWN.
  bus.send_results = {ENOBUFS, 0, ENOBUFS, ENOBUFS, ENOBUFS, ENETDOWN};
  Replayer r(
      o, [&] { return std::make_unique<FakeCanSocket>(bus); }, clock);
  const ReplayStats st = r.play(sampleLog());
  EXPECT_EQ(st.sent, 2u);  // frames 1 and 4
  EXPECT_EQ(st.dropped, 1u);
  EXPECT_EQ(st.failed, 1u);
  EXPECT_EQ(st.retries, 3u);
}

TEST(Replay, UnopenableInterfaceIsAnError) {
  FakeClock clock;
  FakeBus bus;
  bus.open_results = {ENODEV};
  ReplayOptions o;
  o.default_iface = "vcan7";
  Replayer r(
      o, [&] { return std::make_unique<FakeCanSocket>(bus); }, clock);
  try {
    r.play(sampleLog());
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot open CAN interface vcan7: No such device");
  }
}

TEST(ReplayArgs, ParsesTheDocumentedFlags) {
  const ReplayCommandLine cl = parseReplayArgs({"run/can.log", "--iface", "vcan1", "--speed", "2.5", "--map",
                                                "vcan1=vcan0", "--map", "vcan2=can1", "--ids", "210,00001abc"});
  EXPECT_EQ(cl.log_path, "run/can.log");
  EXPECT_EQ(cl.options.default_iface, "vcan1");
  EXPECT_DOUBLE_EQ(cl.options.speed, 2.5);
  // canplayer's order: OUT=LOGGED
  EXPECT_EQ(cl.options.iface_map.at("can1"), "vcan2");
  EXPECT_EQ(cl.options.iface_map.at("vcan0"), "vcan1");
  EXPECT_EQ(cl.options.only_ids, (std::set<CanId>{{0x210, false}, {0x1ABC, true}}));
}

TEST(ReplayArgs, BadInputNamesTheOption) {
  auto err = [](std::vector<std::string> a) {
    try {
      parseReplayArgs(a);
    } catch (const CanConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err({"x.log"}), "scvbench replay: missing --iface IFACE");
  EXPECT_EQ(err({"--iface", "vcan0"}), "scvbench replay: missing LOG (a candump log file)");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--speed", "0"}), "scvbench replay: --speed '0' must be a number > 0");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--speed", "fast"}),
            "scvbench replay: --speed 'fast' must be a number > 0");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--map", "vcan0"}),
            "scvbench replay: --map 'vcan0' must be OUT=LOGGED (output interface = logged interface, as canplayer's "
            "<write-if>=<log-if>)");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--map", "vcan1=can0", "--map", "vcan2=can0"}),
            "scvbench replay: --map 'vcan2=can0': frames logged on can0 are already mapped to vcan1");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--ids", "800"}),
            "scvbench replay: --ids: '800' is beyond the 11-bit range 000..7FF");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--ids", "0110"}),
            "scvbench replay: --ids: '0110': write an 11-bit id with up to 3 hex digits (110) and a 29-bit one with 8 "
            "(00000110), as candump does");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--ids", "20000000"}),
            "scvbench replay: --ids: '20000000' is beyond the 29-bit range 00000000..1FFFFFFF");
  EXPECT_EQ(err({"x.log", "--iface"}), "scvbench replay: --iface needs a value");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--loop"}), "scvbench replay: unknown option '--loop'");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--ids", "21x"}),
            "scvbench replay: --ids: '21x' is not a hex CAN id (e.g. 210)");
}

// --ids 110 is the 11-bit id only: a 29-bit frame 0x110 is another frame (and --ids 00000110 the reverse).
TEST(Replay, IdFilterRespectsTheExtendedFlag) {
  std::vector<LogEntry> log;
  for (int k = 0; k < 4; ++k) {
    LogEntry e;
    e.sec = 1;
    e.usec = 1000 * k;
    e.iface = "vcan0";
    e.frame.id = 0x110;
    e.frame.extended = k % 2 == 1;
    e.frame.dlc = 1;
    e.frame.data[0] = static_cast<uint8_t>(k);
    log.push_back(e);
  }
  for (bool ext : {false, true}) {
    Rig rig;
    ReplayOptions o;
    o.default_iface = "vcan0";
    o.only_ids = parseReplayArgs({"x.log", "--iface", "vcan0", "--ids", ext ? "00000110" : "110"}).options.only_ids;
    const ReplayStats st = rig.make(o).play(log);
    EXPECT_EQ(st.sent, 2u);
    EXPECT_EQ(st.skipped, 2u);
    ASSERT_EQ(rig.buses["vcan0"].sent.size(), 2u);
    for (const auto& f : rig.buses["vcan0"].sent) EXPECT_EQ(f.extended, ext);
  }
}

// A map whose logged side is not in the log (the reversed order LOGGED=OUT, typically) is bad input
// naming it, not a silent replay of everything onto --iface.
TEST(Replay, MapNamingNoLoggedInterfaceIsRefused) {
  std::vector<LogEntry> log(2);
  log[0].iface = "vcan0";
  log[1].iface = "can1";
  auto err = [&](std::vector<std::string> a) {
    try {
      checkReplayMap(parseReplayArgs(a).options, log, "rec.log");
    } catch (const CanConfigError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(err({"rec.log", "--iface", "vcan9", "--map", "vcan1=vcan0", "--map", "vcan2=can1"}), "");
  EXPECT_EQ(err({"rec.log", "--iface", "vcan9", "--map", "vcan0=vcan1"}),
            "scvbench replay: --map vcan0=vcan1: rec.log has no frame logged on vcan1 (logged: can1, vcan0); --map "
            "takes canplayer's order OUT=LOGGED; did you mean --map vcan1=vcan0?");
  EXPECT_EQ(err({"rec.log", "--iface", "vcan9", "--map", "x=y"}),
            "scvbench replay: --map x=y: rec.log has no frame logged on y (logged: can1, vcan0); --map takes "
            "canplayer's order OUT=LOGGED");
}
