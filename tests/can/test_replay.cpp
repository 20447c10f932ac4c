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
  o.only_ids = {0x710, 0x110};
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
                                                "vcan0=vcan1", "--map", "can1=vcan2", "--ids", "210,1abc"});
  EXPECT_EQ(cl.log_path, "run/can.log");
  EXPECT_EQ(cl.options.default_iface, "vcan1");
  EXPECT_DOUBLE_EQ(cl.options.speed, 2.5);
  EXPECT_EQ(cl.options.iface_map.at("can1"), "vcan2");
  EXPECT_EQ(cl.options.only_ids, (std::set<uint32_t>{0x210, 0x1ABC}));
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
            "scvbench replay: --map 'vcan0' must be from=to (logged interface = output interface)");
  EXPECT_EQ(err({"x.log", "--iface"}), "scvbench replay: --iface needs a value");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--loop"}), "scvbench replay: unknown option '--loop'");
  EXPECT_EQ(err({"x.log", "--iface", "vcan0", "--ids", "21x"}),
            "scvbench replay: --ids: '21x' is not a hex CAN id (e.g. 210)");
}
