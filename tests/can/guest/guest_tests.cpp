// CAN tests that need a real kernel with SocketCAN: run by tests/can/qemu/run-in-guest.sh inside a
// qemu guest, each in a fresh working directory with a fresh vcan0 up. Not run on the host.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>

#include "guest_support.hpp"
#include "scv/can/gateway_link.hpp"
#include "scv/can/servo_model.hpp"

using namespace scv::can;
using namespace scv::can::guest;

namespace {

const std::string kDbc = std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc";
constexpr double kHalfLsb = 0.5e-4;  // deflection factor 1e-4 rad
const char* kIp = "/usr/sbin/ip";    // iproute2 (busybox's own ip has no 'type vcan')
const char* kTc = "/usr/sbin/tc";

CanLinkConfig linkConfig(const std::string& iface = "vcan0") {
  CanLinkConfig c;
  c.enabled = true;
  c.iface = iface;
  c.dbc_path = kDbc;
  c.heartbeat_period_s = 0;
  c.reopen_period_s = 0.05;
  return c;
}

std::vector<LogEntry> onlyId(const std::vector<LogEntry>& log, uint32_t id) {
  std::vector<LogEntry> out;
  for (const auto& e : log)
    if (e.frame.id == id) out.push_back(e);
  return out;
}

// candump -L has bound its socket once it runs; under TCG give it time to get there.
constexpr double kCandumpStartup = 0.7;

void addVcan(const std::string& name) {
  // groups share the guest: an interface an earlier group created is replaced by a fresh one
  sh(std::string(kIp) + " link del dev " + name + " 2>/dev/null");
  ASSERT_EQ(sh(std::string(kIp) + " link add dev " + name + " type vcan && " + kIp + " link set up " + name), 0);
}

// Absolute-deadline period loop (as the real-time bench runs).
class Period {
 public:
  explicit Period(double dt) : dt_(dt), next_(monotonic()) {}
  void wait() {
    next_ += dt_;
    Clock& c = systemClock();
    c.sleepUntil(next_);
  }

 private:
  double dt_, next_;
};

}  // namespace

TEST(GuestTx, CandumpCapturesCommandsThatDecodeToTheCommandedValues) {
  Background dump("candump -L vcan0 > tx.log");
  sleepSeconds(kCandumpStartup);
  GatewayCanLink link(linkConfig(), "link.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  std::vector<Vec2> commanded;
  for (int k = 0; k < 60; ++k) {
    Vec2 u(0.3 * std::sin(k / 5.0), -0.2 * std::cos(k / 7.0));
    if (k % 10 == 9) u[0] = 1.3;  // beyond the DBC range: saturates, flagged
    commanded.push_back(u);
    ASSERT_TRUE(link.sendFinCommand(0.008 * k, u).sent) << link.lastError();
    sleepSeconds(0.002);
  }
  sleepSeconds(0.3);
  dump.stop(SIGINT);
  const auto cap = onlyId(readCanLog("tx.log"), link.protocol().finCommandId());
  ASSERT_EQ(cap.size(), commanded.size());
  for (size_t k = 0; k < cap.size(); ++k) {
    EXPECT_EQ(cap[k].iface, "vcan0");
    FrameCheck chk;
    const FinCommand c = link.protocol().decodeFinCommand(cap[k].frame, &chk);
    ASSERT_TRUE(chk.ok()) << k;
    const double want_f = std::clamp(commanded[k][0], -1.0, 1.0);
    EXPECT_NEAR(c.deflection[0], want_f, kHalfLsb) << k;
    EXPECT_NEAR(c.deflection[1], commanded[k][1], kHalfLsb) << k;
    EXPECT_EQ(c.counter, k % 16);
    EXPECT_EQ(c.saturated_flag, k % 10 == 9) << k;
  }
  // The link's own frame log holds the same frames in the same order.
  const auto own = onlyId(readCanLog("link.log"), link.protocol().finCommandId());
  ASSERT_EQ(own.size(), cap.size());
  for (size_t k = 0; k < cap.size(); ++k) EXPECT_EQ(formatFrame(own[k].frame), formatFrame(cap[k].frame)) << k;
  EXPECT_EQ(link.stats().commands_saturated, 6u);
}

TEST(GuestRx, CansendFramesAreDecodedOrRejectedAsSpecified) {
  GatewayCanLink link(linkConfig(), "rx.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  const CanProtocol& p = link.protocol();
  ActuatorFeedbackValues v1, v2;
  v1.measured = Vec2(0.1234, -0.0321);
  v1.status.fin_rate_limit = true;
  v1.counter = 0;
  v2.measured = Vec2(-0.2, 0.05);
  v2.status.cmd_timeout = true;
  v2.counter = 1;
  CanFrame bad_crc = p.encodeFeedback(v2);
  bad_crc.data[7] ^= 0x5A;
  const std::vector<std::string> frames = {
      formatFrame(p.encodeFeedback(v1)), formatFrame(bad_crc), "123#1122", "210#0011" /* short */, "210#R" /* RTR */,
      formatFrame(p.encodeFeedback(v2))};
  for (const auto& f : frames) ASSERT_EQ(sh("cansend vcan0 " + f), 0) << f;
  std::vector<ActuatorFeedback> got;
  const double until = monotonic() + 3.0;
  while (got.size() < 3 && monotonic() < until) {
    auto r = link.poll(0.1);
    got.insert(got.end(), r.feedback.begin(), r.feedback.end());
  }
  ASSERT_EQ(got.size(), 3u);  // v1, the CRC-bad one, v2 (short/RTR/foreign are not feedback)
  EXPECT_TRUE(got[0].crc_ok);
  EXPECT_NEAR(got[0].values.measured[0], 0.1234, kHalfLsb);
  EXPECT_NEAR(got[0].values.measured[1], -0.0321, kHalfLsb);
  EXPECT_TRUE(got[0].values.status.fin_rate_limit);
  EXPECT_FALSE(got[1].crc_ok);
  EXPECT_TRUE(got[2].crc_ok);
  EXPECT_TRUE(got[2].counter_ok);
  EXPECT_TRUE(got[2].values.status.cmd_timeout);
  const CanLinkStats& s = link.stats();
  EXPECT_EQ(s.rx_frames, 5u);  // the foreign 0x123 is not queued on the socket (CAN_RAW_FILTER)
  EXPECT_EQ(s.rx_foreign, 0u);
  EXPECT_EQ(s.rx_malformed, 2u);
  EXPECT_EQ(s.rx_crc_errors, 1u);
  EXPECT_EQ(s.rx_counter_errors, 0u);
  ASSERT_TRUE(link.latestFeedback());
  EXPECT_NEAR(link.latestFeedback()->values.measured[0], -0.2, kHalfLsb);
  EXPECT_EQ(readCanLog("rx.log").size(), 5u);  // every received frame logged (incl. rejected)
}

TEST(GuestRx, CanplayerFramesReachTheLinkInOrder) {
  GatewayCanLink link(linkConfig(), "");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  {
    std::ofstream f("play.log");
    for (int k = 0; k < 20; ++k) {
      ActuatorFeedbackValues v;
      v.measured = Vec2(0.01 * k, -0.005 * k);
      v.counter = static_cast<uint8_t>(k & 0x0F);
      LogEntry e;
      e.sec = 1700000000;
      e.usec = 5000 * k;
      e.iface = "can7";  // mapped onto vcan0 below, as canplayer's assignment does
      e.frame = link.protocol().encodeFeedback(v);
      f << formatLogLine(e) << "\n";
    }
  }
  ASSERT_EQ(sh("canplayer -I play.log vcan0=can7"), 0);
  std::vector<ActuatorFeedback> got;
  const double until = monotonic() + 3.0;
  while (got.size() < 20 && monotonic() < until) {
    auto r = link.poll(0.1);
    got.insert(got.end(), r.feedback.begin(), r.feedback.end());
  }
  ASSERT_EQ(got.size(), 20u);
  for (int k = 0; k < 20; ++k) {
    EXPECT_TRUE(got[k].crc_ok && got[k].counter_ok) << k;
    EXPECT_NEAR(got[k].values.measured[0], 0.01 * k, kHalfLsb) << k;
  }
  EXPECT_EQ(link.stats().rx_counter_errors, 0u);
}

namespace {
struct TimingError {
  double mean_abs = 0, p95_abs = 0, max_abs = 0, span_error = 0;
};
// Compares inter-frame intervals of two captures of the same sequence (the second scaled by speed).
TimingError compareTiming(const std::vector<LogEntry>& rec, const std::vector<LogEntry>& rep, double speed) {
  TimingError te;
  std::vector<double> errs;
  for (size_t i = 1; i < rec.size(); ++i) {
    const double want = (rec[i].timeUs() - rec[i - 1].timeUs()) * 1e-6 / speed;
    const double got = (rep[i].timeUs() - rep[i - 1].timeUs()) * 1e-6;
    errs.push_back(std::abs(got - want));
  }
  te.mean_abs = std::accumulate(errs.begin(), errs.end(), 0.0) / errs.size();
  std::sort(errs.begin(), errs.end());
  te.max_abs = errs.back();
  te.p95_abs = errs[static_cast<size_t>(0.95 * (errs.size() - 1))];
  te.span_error = std::abs((rep.back().timeUs() - rep.front().timeUs()) * 1e-6 -
                           (rec.back().timeUs() - rec.front().timeUs()) * 1e-6 / speed);
  return te;
}
}  // namespace

// Tolerances for timing in the TCG guest (see docs/can.md). The guest's clock and timer interrupts
// are emulated by one host thread that also runs the guest kernel, the replayer and candump, on a
// 2-core host shared with other builds: a single wake-up can be late by several ms. Measured here,
// can-utils' own canplayer shows the same: mean |interval error| 2.5 ms, max 12.6 ms (ours: 2.3 to
// 2.6 ms, max 10 to 17 ms). The replayer's schedule is absolute, so such lateness does not
// accumulate: the span (first to last frame) stays within a few ms. Exact scheduling is proven on
// the host with a fake clock (test_replay.cpp); here the bounds are what TCG can guarantee with
// margin for a loaded host: 95 % of the intervals within 20 ms (2.5 control periods), mean 5 ms,
// span 20 ms over 1.1 s (< 2 %). The maximum is printed, not asserted: a vCPU thread descheduled by
// the host for tens of ms says nothing about the replayer.
constexpr double kP95IntervalError = 0.020;   // s, 95th percentile of |interval error|
constexpr double kMeanIntervalError = 0.005;  // s
constexpr double kSpanError = 0.020;          // s, first to last frame

TEST(GuestReplay, ReplayReproducesIdsDataOrderAndTiming) {
  // Record: the gateway link at the control period (8 ms) with heartbeats, to its frame log.
  {
    CanLinkConfig c = linkConfig();
    c.heartbeat_period_s = 0.1;
    GatewayCanLink link(c, "rec.log");
    ASSERT_TRUE(link.ifaceUp()) << link.lastError();
    Period period(0.008);
    for (int k = 0; k < 125; ++k) {
      ASSERT_TRUE(link.sendFinCommand(0.008 * k, Vec2(0.1 * std::sin(k / 10.0), 0.02)).sent);
      period.wait();
    }
  }
  const auto rec = readCanLog("rec.log");
  ASSERT_EQ(rec.size(), 125u + 10u);
  addVcan("vcan1");
  for (double speed : {1.0, 2.0}) {
    const std::string cap = "replay-x" + std::to_string(static_cast<int>(speed)) + ".log";
    Background dump("candump -L vcan1 > " + cap);
    sleepSeconds(kCandumpStartup);
    std::ostringstream cmd;
    cmd << "scvbench replay rec.log --iface vcan9 --map vcan1=vcan0 --speed " << speed;  // OUT=LOGGED, as canplayer
    ASSERT_EQ(sh(cmd.str()), 0) << cmd.str();
    sleepSeconds(0.3);
    dump.stop(SIGINT);
    const auto rep = readCanLog(cap);
    ASSERT_EQ(rep.size(), rec.size()) << "speed " << speed;
    for (size_t i = 0; i < rec.size(); ++i) {
      EXPECT_EQ(rep[i].iface, "vcan1");
      ASSERT_EQ(formatFrame(rep[i].frame), formatFrame(rec[i].frame)) << "frame " << i << " speed " << speed;
    }
    const TimingError te = compareTiming(rec, rep, speed);
    std::printf(
        "replay timing x%.0f: |dt error| mean %.3f ms, p95 %.3f ms, max %.3f ms, span error %.3f ms over %zu frames\n",
        speed, te.mean_abs * 1e3, te.p95_abs * 1e3, te.max_abs * 1e3, te.span_error * 1e3, rec.size());
    EXPECT_LT(te.p95_abs, kP95IntervalError);
    EXPECT_LT(te.mean_abs, kMeanIntervalError);
    EXPECT_LT(te.span_error, kSpanError);
  }
  // can-utils' canplayer reads the bench's log as well.
  Background dump("candump -L vcan1 > canplayer.log");
  sleepSeconds(kCandumpStartup);
  ASSERT_EQ(sh("canplayer -I rec.log vcan1=vcan0"), 0);
  sleepSeconds(0.3);
  dump.stop(SIGINT);
  const auto rep = readCanLog("canplayer.log");
  ASSERT_EQ(rep.size(), rec.size());
  for (size_t i = 0; i < rec.size(); ++i) EXPECT_EQ(formatFrame(rep[i].frame), formatFrame(rec[i].frame)) << i;
  const TimingError te = compareTiming(rec, rep, 1.0);
  std::printf("canplayer timing: |dt error| mean %.3f ms, p95 %.3f ms, max %.3f ms, span error %.3f ms\n",
              te.mean_abs * 1e3, te.p95_abs * 1e3, te.max_abs * 1e3, te.span_error * 1e3);
}

TEST(GuestIfaceDown, InterfaceDownOrDeletedMidRunIsSurvivedReportedAndRecovered) {
  GatewayCanLink link(linkConfig(), "down.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  std::unique_ptr<CanSocket> probe;  // a receiver opened after the last re-creation
  uint64_t probe_frames = 0;
  bool saw_error_text = false;
  Period period(0.008);
  for (int k = 0; k < 220; ++k) {
    if (k == 40) ASSERT_EQ(sh(std::string(kIp) + " link set vcan0 down"), 0);
    if (k == 90) ASSERT_EQ(sh(std::string(kIp) + " link set vcan0 up"), 0);
    if (k == 120) ASSERT_EQ(sh(std::string(kIp) + " link del vcan0"), 0);
    if (k == 150) addVcan("vcan0");
    if (k == 160) {
      probe = makeSocketCanSocket();
      ASSERT_EQ(probe->open("vcan0"), 0);
    }
    link.sendFinCommand(0.008 * k, Vec2(0.05, 0.01));  // must never throw
    link.poll();
    if (!link.lastError().empty()) saw_error_text = true;
    if (probe) {
      CanFrame f;
      while (probe->receive(f, 0) == 0) probe_frames += f.id == link.protocol().finCommandId();
    }
    if (k == 60) {
      EXPECT_FALSE(link.ifaceUp());
      EXPECT_EQ(link.lastError().rfind("CAN interface vcan0: interface is down", 0), 0u) << link.lastError();
    }
    if (k == 135) {
      EXPECT_FALSE(link.ifaceUp());
      EXPECT_EQ(link.lastError().rfind("CAN interface vcan0: no such interface", 0), 0u) << link.lastError();
    }
    period.wait();
  }
  const CanLinkStats& s = link.stats();
  std::printf("iface down: down events %llu, recoveries %llu, failed (down) %llu, sent %llu\n",
              (unsigned long long)s.iface_down_events, (unsigned long long)s.iface_recoveries,
              (unsigned long long)s.tx_failed_down, (unsigned long long)s.tx_commands);
  EXPECT_TRUE(saw_error_text);
  EXPECT_EQ(s.iface_down_events, 2u);
  EXPECT_EQ(s.iface_recoveries, 2u);
  EXPECT_TRUE(link.ifaceUp());
  EXPECT_EQ(link.lastError(), "");
  EXPECT_GT(s.tx_failed_down, 40u);  // ~50 periods down + ~30 deleted, minus reopen latency
  // Every command after the probe opened reached the bus (the link recovered onto the new vcan0).
  EXPECT_GE(probe_frames, 58u);
  EXPECT_LE(probe_frames, 60u);
}

TEST(GuestTxQueue, FullTransmitQueueIsRetriedBoundedDroppedCountedAndSurvived) {
  // A token bucket of 1 kbit/s with room for two frames: the kernel's qdisc overflows almost at
  // once and can_send returns ENOBUFS, as a real controller's full queue does.
  ASSERT_EQ(sh(std::string(kTc) + " qdisc add dev vcan0 root tbf rate 1kbit burst 16 limit 32"), 0);
  CanLinkConfig c = linkConfig();
  c.max_tx_retries = 3;
  c.tx_retry_backoff_s = 0.0002;
  GatewayCanLink link(c, "");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  std::vector<double> call_s;
  for (int k = 0; k < 100; ++k) {
    const double t0 = monotonic();
    link.sendFinCommand(0.008 * k, Vec2(0.1, 0.0));
    call_s.push_back(monotonic() - t0);
  }
  std::sort(call_s.begin(), call_s.end());
  const CanLinkStats& s = link.stats();
  std::printf("full queue: sent %llu, dropped %llu, retries %llu, send call p50 %.2f ms, p90 %.2f ms, max %.2f ms\n",
              (unsigned long long)s.tx_commands, (unsigned long long)s.tx_dropped_enobufs,
              (unsigned long long)s.tx_retries, call_s[50] * 1e3, call_s[90] * 1e3, call_s.back() * 1e3);
  EXPECT_GT(s.tx_dropped_enobufs, 80u);
  EXPECT_EQ(s.tx_commands + s.tx_dropped_enobufs, 100u);
  // Bounded retry: exactly 3 retries per dropped frame, never more than 3 per frame.
  EXPECT_GE(s.tx_retries, 3 * s.tx_dropped_enobufs);
  EXPECT_LE(s.tx_retries, 3u * 100u);
  EXPECT_TRUE(link.ifaceUp());  // a full queue is not a down interface
  // The bound in time is 3 x 0.2 ms of sleep plus four syscalls; under TCG one timer wake-up can be
  // late by ~10 ms, and by far more when the host deschedules the vCPU thread (seen: 93 ms once,
  // with four other builds running), so only "does not block" is asserted, on percentiles.
  EXPECT_LT(call_s[50], 0.010);
  EXPECT_LT(call_s[90], 0.025);
  ASSERT_EQ(sh(std::string(kTc) + " qdisc del dev vcan0 root"), 0);
  const uint64_t before = s.tx_commands;
  for (int k = 0; k < 10; ++k) EXPECT_TRUE(link.sendFinCommand(1.0 + 0.008 * k, Vec2(0.1, 0.0)).sent);
  EXPECT_EQ(link.stats().tx_commands, before + 10);
}

TEST(GuestServo, FinServoAnswersEachCommandLikeTheServoModel) {
  ServoConfig sc;
  sc.time_constant_s = 0.02;
  sc.rate_limit_rad_s = 3.0;
  sc.travel_rad = 0.4;
  sc.period_s = 0.008;
  Background servo(
      "scv-fin-servo --iface vcan0 --tau 0.02 --rate 3 --travel 0.4 --period 0.008 --log servo.log 2> servo.err");
  GatewayCanLink link(linkConfig(), "gw.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  // Wait until the servo answers (process start-up under TCG), commanding neutral.
  int warmup = 0;
  for (; warmup < 100; ++warmup) {
    link.sendFinCommand(0, Vec2::Zero());
    if (!link.poll(0.1).feedback.empty()) break;
  }
  ASSERT_LT(warmup, 100) << "fin servo never answered";
  link.poll(0.05);  // drain
  ServoModel ref(sc);
  for (int k = 0; k < 80; ++k) {
    const Vec2 u(k < 40 ? 0.3 : -0.5, k < 40 ? -0.05 : 0.02);  // second half beyond travel
    link.sendFinCommand(0.008 * k, u);
    const CanPollResult r = link.poll(0.5);
    ASSERT_EQ(r.feedback.size(), 1u) << "step " << k;
    const ActuatorFeedback& fb = r.feedback[0];
    EXPECT_EQ(fb.values.cmd_counter_echo, (warmup + 1 + k) % 16) << k;  // answers this very command
    EXPECT_TRUE(fb.crc_ok);
    EXPECT_TRUE(fb.counter_ok) << k;
    // The servo sees the quantised command; the reference gets the same.
    const Vec2 uq((std::round(u[0] / 1e-4)) * 1e-4, std::round(u[1] / 1e-4) * 1e-4);
    const ServoOutput want = ref.step(0.008, uq);
    EXPECT_NEAR(fb.values.measured[0], want.position[0], kHalfLsb + 1e-9) << k;
    EXPECT_NEAR(fb.values.measured[1], want.position[1], kHalfLsb + 1e-9) << k;
    EXPECT_EQ(fb.values.status.fin_rate_limit, want.rate_limited[0]) << k;
    EXPECT_EQ(fb.values.status.fin_travel_limit, want.travel_limited[0]) << k;
    EXPECT_FALSE(fb.values.status.cmd_rejected);
  }
  // A command with a broken CRC is answered with CmdRejected, the previous command kept.
  CanFrame bad = link.protocol().encodeFinCommand(Vec2(0.1, 0.1), 0);
  bad.data[7] ^= 0xFF;
  ASSERT_EQ(sh("cansend vcan0 " + formatFrame(bad)), 0);
  const CanPollResult r = link.poll(0.5);
  ASSERT_EQ(r.feedback.size(), 1u);
  EXPECT_TRUE(r.feedback[0].values.status.cmd_rejected);
  EXPECT_NEAR(r.feedback[0].values.measured[0], ref.step(0.008, Vec2(-0.5, 0.02)).position[0], kHalfLsb + 1e-9);
  EXPECT_EQ(servo.stop(SIGTERM), 0);
  std::ifstream err("servo.err");
  std::stringstream ss;
  ss << err.rdbuf();
  EXPECT_NE(ss.str().find("rejected=1"), std::string::npos) << ss.str();
}

TEST(GuestServo, RealTimeServoSendsFeedbackEachPeriodAndFlagsCommandTimeout) {
  GatewayCanLink link(linkConfig(), "");
  ASSERT_TRUE(link.ifaceUp());
  Background servo("scv-fin-servo --iface vcan0 --mode realtime --period 0.008 2> servo.err");
  // Wait for the first feedback, then count for one second without sending any command.
  double until = monotonic() + 10.0;
  while (link.poll(0.1).feedback.empty() && monotonic() < until) {
  }
  std::vector<ActuatorFeedback> got;
  until = monotonic() + 1.0;
  while (monotonic() < until) {
    auto r = link.poll(0.05);
    got.insert(got.end(), r.feedback.begin(), r.feedback.end());
  }
  std::printf("real-time servo: %zu feedback frames in 1 s (125 nominal)\n", got.size());
  // TCG: the servo's timer can slip, but its absolute schedule catches up; allow 20 % either way.
  EXPECT_GT(got.size(), 100u);
  EXPECT_LT(got.size(), 150u);
  ASSERT_FALSE(got.empty());
  EXPECT_TRUE(got.back().values.status.cmd_timeout);
  // Commands clear the timeout flag.
  for (int k = 0; k < 30; ++k) {
    link.sendFinCommand(0.008 * k, Vec2(0.1, 0));
    sleepSeconds(0.008);
  }
  auto r = link.poll(0.05);
  ASSERT_FALSE(r.feedback.empty());
  EXPECT_FALSE(r.feedback.back().values.status.cmd_timeout);
  EXPECT_EQ(servo.stop(SIGTERM), 0);
}

namespace {

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// "key=N" in the servo's exit line.
long servoCounter(const std::string& text, const std::string& key) {
  const size_t k = text.find(" " + key + "=");
  if (k == std::string::npos) return -1;
  return std::stol(text.substr(k + key.size() + 2));
}

void setMtu(const std::string& iface, int mtu) {
  ASSERT_EQ(sh(std::string(kIp) + " link set " + iface + " down && " + kIp + " link set " + iface + " mtu " +
               std::to_string(mtu) + " && " + kIp + " link set " + iface + " up"),
            0);
}

}  // namespace

// The link's can.log stamps a received frame with the kernel's receive time (SO_TIMESTAMPNS), not
// the time it was read: 40 ACT_FB frames sent 10 ms apart and read in one go 0.5 s later carry the
// same stamps as candump -L's (within 1 ms), spanning the 0.4 s they took on the bus.
TEST(GuestStamps, ReceiveStampsAgreeWithCandumpWithin1ms) {
  Background dump("candump -L vcan0 > dump.log");
  sleepSeconds(kCandumpStartup);
  GatewayCanLink link(linkConfig(), "stamp.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  auto tx = makeSocketCanSocket();
  ASSERT_EQ(tx->open("vcan0"), 0);
  Period period(0.010);
  for (int k = 0; k < 40; ++k) {
    ActuatorFeedbackValues v;
    v.measured = Vec2(0.001 * k, 0);
    v.counter = static_cast<uint8_t>(k & 0x0F);
    ASSERT_EQ(tx->send(link.protocol().encodeFeedback(v)), 0);
    period.wait();
  }
  sleepSeconds(0.5);  // the frames wait in the socket's queue
  size_t n = 0;
  for (int i = 0; i < 20 && n < 40; ++i) n += link.poll(0.05).feedback.size();
  ASSERT_EQ(n, 40u);
  sleepSeconds(0.3);
  dump.stop(SIGINT);
  const auto ours = readCanLog("stamp.log");
  const auto theirs = onlyId(readCanLog("dump.log"), 0x210);
  ASSERT_EQ(ours.size(), 40u);
  ASSERT_EQ(theirs.size(), 40u);
  double max_diff = 0;
  for (size_t k = 0; k < 40; ++k) {
    ASSERT_EQ(formatFrame(ours[k].frame), formatFrame(theirs[k].frame)) << k;
    const double d = std::abs(static_cast<double>(ours[k].timeUs() - theirs[k].timeUs())) * 1e-6;
    max_diff = std::max(max_diff, d);
    EXPECT_LE(d, 1e-3) << "frame " << k;
  }
  const double span = (ours.back().timeUs() - ours.front().timeUs()) * 1e-6;
  std::printf(
      "receive stamps vs candump -L: max |difference| %.6f ms over 40 frames; span %.3f s (sent over 0.39 s, "
      "read at once)\n",
      max_diff * 1e3, span);
  EXPECT_GT(span, 0.3);                          // stamps of reading would all fall within a few ms
  EXPECT_EQ(link.stats().rx_hw_timestamps, 0u);  // vcan has no hardware clock
}

// A cangen flood (3000 ACT_FB-id frames and 3000 foreign ones, no gap) while the link does not
// read: the kernel's receive queue overflows; SO_RXQ_OVFL counts every frame lost, candump-style
// DROPCOUNT lines go to the log, and the foreign frames are never queued (CAN_RAW_FILTER), so
// none is read or logged.
TEST(GuestFlood, FloodOverflowIsCountedAndForeignFramesAreNotRead) {
  GatewayCanLink link(linkConfig(), "flood.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  ASSERT_EQ(sh("cangen vcan0 -g 0 -I 210 -L 8 -D r -n 3000 -i && cangen vcan0 -g 0 -I 123 -L 8 -D r -n 3000 -i"), 0);
  auto drain = [&] {
    uint64_t before = ~0ULL;
    for (int polls = 0; link.stats().rx_frames != before && polls < 200; ++polls) {
      before = link.stats().rx_frames;
      link.poll(0.05);
    }
  };
  drain();
  // The kernel hands the drop total over with the next frame queued: frames lost after the last
  // queued one show up with the next one (here a single cansend).
  ASSERT_EQ(sh("cansend vcan0 210#0000000000000000"), 0);
  drain();
  const CanLinkStats& s = link.stats();
  std::printf("flood: %llu of 3001 ACT_FB-id frames read, %llu dropped (SO_RXQ_OVFL), %llu foreign read\n",
              (unsigned long long)s.rx_frames, (unsigned long long)s.rx_dropped_overflow,
              (unsigned long long)s.rx_foreign);
  EXPECT_GT(s.rx_dropped_overflow, 0u);
  EXPECT_EQ(s.rx_frames + s.rx_dropped_overflow, 3001u);  // every frame read or counted as dropped
  EXPECT_EQ(s.rx_foreign, 0u);
  CanLogInfo info;
  const auto log = readCanLog("flood.log", &info);
  EXPECT_EQ(log.size(), s.rx_frames);
  EXPECT_TRUE(onlyId(log, 0x123).empty());
  EXPECT_GT(info.dropcount_lines, 0u);
  EXPECT_EQ(info.dropped_frames, s.rx_dropped_overflow);
  EXPECT_NE(statsJson(s).find("\"rx_dropped_overflow\": " + std::to_string(s.rx_dropped_overflow) + ","),
            std::string::npos);
}

// The servo's socket likewise: stopped (SIGSTOP) during a flood of FIN_CMD-id frames, it counts
// what its queue lost once it runs again, and reads none of the foreign frames; it counts error
// frames and the bus state as the gateway does.
TEST(GuestFlood, ServoCountsItsReceiveOverflowAndReadsNoForeignFrames) {
  Background servo("scv-fin-servo --iface vcan0 --log servo.log 2> servo.err");
  GatewayCanLink link(linkConfig(), "");
  int warmup = 0;
  for (; warmup < 100; ++warmup) {
    link.sendFinCommand(0, Vec2::Zero());
    if (!link.poll(0.1).feedback.empty()) break;
  }
  ASSERT_LT(warmup, 100) << "fin servo never answered";
  link.poll(0.2);
  const int warm_commands = warmup + 1;
  ASSERT_EQ(sh("kill -STOP $(pidof scv-fin-servo)"), 0);
  ASSERT_EQ(sh("cangen vcan0 -g 0 -I 110 -L 8 -D r -n 3000 -i && cangen vcan0 -g 0 -I 321 -L 8 -D r -n 3000 -i"), 0);
  ASSERT_EQ(sh("kill -CONT $(pidof scv-fin-servo)"), 0);
  sleepSeconds(3.0);
  link.sendFinCommand(0, Vec2::Zero());  // the next frame queued brings the drop total
  // and a controller's bus-off report reaches the servo's socket too (CAN_RAW_ERR_FILTER)
  ASSERT_EQ(sh("cansend vcan0 20000040#0000000000000000"), 0);
  sleepSeconds(1.0);
  EXPECT_EQ(servo.stop(SIGTERM), 0);
  const std::string err = slurp("servo.err");
  std::printf("servo: %s", err.c_str());
  const long commands = servoCounter(err, "commands"), dropped = servoCounter(err, "rx_dropped_overflow");
  EXPECT_GT(dropped, 0) << err;
  // every flood frame handled or counted as dropped (the warm-up commands the servo saw, 1 to
  // warm_commands of them, and the last command come on top)
  EXPECT_GE(commands + dropped, 3000 + 1 + 1) << err;
  EXPECT_LE(commands + dropped, 3000 + 1 + warm_commands) << err;
  EXPECT_EQ(servoCounter(err, "error_frames"), 1) << err;
  EXPECT_EQ(servoCounter(err, "bus_off"), 1) << err;
  EXPECT_NE(err.find(" bus_state=bus-off"), std::string::npos) << err;
  CanLogInfo info;
  const auto log = readCanLog("servo.log", &info);
  EXPECT_TRUE(onlyId(log, 0x321).empty());
  EXPECT_TRUE(onlyId(log, 0x710).empty());  // heartbeats are not for the servo either
  EXPECT_EQ(static_cast<long>(info.dropped_frames), dropped);
}

// Error frames (cansend of CAN_ERR_FLAG frames on vcan, as a controller reports them): the link
// subscribes (CAN_RAW_ERR_FILTER), tracks error-passive / bus-off / restart, logs them as candump
// does; scvbench replay plays the log back (candump with an error mask sees the same error frames) and a second
// link on the replay's bus reaches the same state.
TEST(GuestErrorFrames, ErrorFramesAreRecordedCountedAndReplayed) {
  addVcan("vcan1");
  GatewayCanLink link(linkConfig(), "err.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  const char* frames[] = {"20000004#0020000000000000", "20000040#0000000000000000", "20000100#0000000000000000",
                          "20000004#0010000000000000"};
  for (const char* f : frames) ASSERT_EQ(sh(std::string("cansend vcan0 ") + f), 0) << f;
  double until = monotonic() + 3.0;
  while (link.stats().rx_error_frames < 4 && monotonic() < until) link.poll(0.1);
  const CanLinkStats& s = link.stats();
  EXPECT_EQ(s.rx_error_frames, 4u);
  EXPECT_EQ(s.bus_error_passive, 2u);  // passive, bus-off, restarted (active), passive again
  EXPECT_EQ(s.bus_off, 1u);
  EXPECT_EQ(s.bus_restarts, 1u);
  EXPECT_EQ(s.bus_state, "error-passive");
  const auto log = readCanLog("err.log");
  ASSERT_EQ(log.size(), 4u);
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(formatFrame(log[k].frame), frames[k]);
  EXPECT_EQ(sh("scvbench can decode err.log > decoded.txt 2> decoded.err"), 0);
  EXPECT_NE(slurp("decoded.txt").find("20000040#0000000000000000 error-frame class=bus-off state=bus-off"),
            std::string::npos)
      << slurp("decoded.txt");
  // replayed onto vcan1: candump (every data frame, error mask all) and a link there see the same
  // error frames
  Background dump("candump -L vcan1,0:0,#FFFFFFFF > replayed.log");
  sleepSeconds(kCandumpStartup);
  GatewayCanLink link1(linkConfig("vcan1"), "");
  ASSERT_EQ(sh("scvbench replay err.log --iface vcan1"), 0);
  until = monotonic() + 3.0;
  while (link1.stats().rx_error_frames < 4 && monotonic() < until) link1.poll(0.1);
  sleepSeconds(0.3);
  dump.stop(SIGINT);
  EXPECT_EQ(link1.stats().rx_error_frames, 4u);
  EXPECT_EQ(link1.stats().bus_off, 1u);
  EXPECT_EQ(link1.stats().bus_state, "error-passive");
  const auto rep = readCanLog("replayed.log");
  ASSERT_EQ(rep.size(), 4u) << slurp("replayed.log");
  for (size_t k = 0; k < 4; ++k) EXPECT_EQ(formatFrame(rep[k].frame), frames[k]);
}

// can.bitrate / can.restart_ms are for real controllers: on vcan the link says so and runs as usual.
TEST(GuestErrorFrames, BitrateOnAVirtualInterfaceIsReportedNotApplied) {
  CanLinkConfig c = linkConfig();
  c.bitrate = 500000;
  c.restart_ms = 100;
  GatewayCanLink link(c, "");
  EXPECT_NE(
      link.setupReport().find("vcan0 is a virtual CAN interface (vcan): can.bitrate / can.restart_ms not applied"),
      std::string::npos)
      << link.setupReport();
  EXPECT_TRUE(link.ifaceUp());
  EXPECT_TRUE(link.sendFinCommand(0, Vec2(0.1, 0)).sent);
}

// CAN FD (can.fd): on vcan with mtu 72 the link sends FIN_CMD as FD frames (candump: "110##1..."),
// the servo (--fd) answers in FD, every command is answered; scvbench replay sends the recorded FD
// frames back out, candump sees the same "##" frames. A classic interface (mtu 16) refuses FD.
TEST(GuestFd, FdRoundTripThroughTheServoCandumpAndReplay) {
  setMtu("vcan0", 72);
  addVcan("vcan1");
  setMtu("vcan1", 72);
  Background servo("scv-fin-servo --iface vcan0 --fd 2> servo.err");
  Background dump("candump -L vcan0 > fd.log");
  sleepSeconds(kCandumpStartup);
  CanLinkConfig c = linkConfig();
  c.fd = true;
  GatewayCanLink link(c, "gw.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  int warmup = 0;
  for (; warmup < 100; ++warmup) {
    link.sendFinCommand(0, Vec2::Zero());
    if (link.awaitCommandAnswer(0.1)) break;
  }
  ASSERT_LT(warmup, 100) << "fin servo never answered";
  for (int k = 0; k < 20; ++k) {
    const Vec2 u(0.01 * k, -0.005 * k);
    ASSERT_TRUE(link.sendFinCommand(0.008 * k, u).sent) << link.lastError();
    const auto fb = link.awaitCommandAnswer(1.0);
    ASSERT_TRUE(fb) << k;
  }
  sleepSeconds(0.3);
  dump.stop(SIGINT);
  EXPECT_EQ(servo.stop(SIGTERM), 0);
  const auto cap = readCanLog("fd.log");
  const auto cmds = onlyId(cap, 0x110), fbs = onlyId(cap, 0x210);
  ASSERT_GE(cmds.size(), 21u);
  ASSERT_GE(fbs.size(), 21u);
  // Debian's 6.1 kernel also sets CANFD_FDF (0x04) on FD frames it delivers: candump prints
  // "110##5..." (BRS | FDF) for the "110##1..." (BRS) the link sent; compared without it.
  auto withoutFdf = [](CanFrame f) {
    f.fd_flags &= CanFrame::kFdBrs | CanFrame::kFdEsi;
    return formatFrame(f);
  };
  for (const auto& e : cmds) {
    EXPECT_TRUE(e.frame.fd);
    EXPECT_EQ(withoutFdf(e.frame).substr(0, 6), "110##1");
  }
  for (const auto& e : fbs) EXPECT_TRUE(e.frame.fd);
  // the link's own log: the same FD frames
  const auto own = onlyId(readCanLog("gw.log"), 0x110);
  ASSERT_EQ(own.size(), cmds.size());
  for (size_t k = 0; k < own.size(); ++k) EXPECT_EQ(withoutFdf(own[k].frame), withoutFdf(cmds[k].frame)) << k;
  // replay the capture onto vcan1
  Background dump1("candump -L vcan1 > fd1.log");
  sleepSeconds(kCandumpStartup);
  ASSERT_EQ(sh("scvbench replay fd.log --iface vcan1"), 0);
  sleepSeconds(0.3);
  dump1.stop(SIGINT);
  const auto rep = readCanLog("fd1.log");
  ASSERT_EQ(rep.size(), cap.size());
  for (size_t k = 0; k < rep.size(); ++k) EXPECT_EQ(withoutFdf(rep[k].frame), withoutFdf(cap[k].frame)) << k;
  // classic MTU: an FD frame cannot be sent
  setMtu("vcan1", 16);
  auto s16 = makeSocketCanSocket();
  CanSocketOptions o;
  o.fd = true;
  s16->setOptions(o);
  ASSERT_EQ(s16->open("vcan1"), 0);
  EXPECT_NE(s16->send(cmds[0].frame), 0);
}

namespace {
std::string readFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}
// "key": N in a flat JSON object (the servo's --stats file)
long jsonField(const std::string& json, const std::string& key) {
  const size_t at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return -1;
  return std::stol(json.substr(at + key.size() + 4));
}
}  // namespace

// End-to-end protection at the gateway end on a real bus: ACT_FB frames from cansend with repeated,
// stale and skipped counters, an out-of-range value with a valid CRC, a reserved bit, another
// message's data ID and a short frame are rejected, counted per reason and never become the latest
// feedback; good frames around them are accepted.
TEST(GuestE2E, GatewayRejectsInjectedFeedbackPerReason) {
  GatewayCanLink link(linkConfig(), "e2e-gw.log");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  const CanProtocol& p = link.protocol();
  auto fb = [&](double pos, uint8_t counter) {
    ActuatorFeedbackValues v;
    v.measured = Vec2(pos, 0.0);
    v.counter = counter;
    return p.encodeFeedback(v);
  };
  CanFrame wild = fb(0.0, 2);
  wild.data[0] = 0xFF;
  wild.data[1] = 0x7F;  // raw 0x7FFF = 3.28 rad
  p.sealCrc(wild);
  CanFrame reserved = fb(0.4, 2);
  reserved.data[4] |= 0x80;  // bit 39
  p.sealCrc(reserved);
  CanFrame other_id = fb(0.4, 2);
  other_id.data[7] = e2eCrc(p.finCommandDataId(), other_id.data.data(), 7);
  const std::vector<std::pair<std::string, E2EReason>> frames = {{formatFrame(fb(0.10, 0)), E2EReason::kOk},
                                                                 {formatFrame(fb(0.11, 1)), E2EReason::kOk},
                                                                 {formatFrame(fb(0.5, 1)), E2EReason::kRepeated},
                                                                 {formatFrame(fb(0.5, 14)), E2EReason::kStale},
                                                                 {formatFrame(fb(0.5, 6)), E2EReason::kSkipped},
                                                                 {formatFrame(wild), E2EReason::kRange},
                                                                 {formatFrame(reserved), E2EReason::kReserved},
                                                                 {formatFrame(other_id), E2EReason::kCrc},
                                                                 {"210#F401", E2EReason::kDlc},
                                                                 {formatFrame(fb(0.12, 2)), E2EReason::kOk}};
  for (const auto& [f, why] : frames) ASSERT_EQ(sh("cansend vcan0 " + f), 0) << f;
  std::vector<ActuatorFeedback> got;
  const double until = monotonic() + 5.0;
  while (link.stats().rx_frames < frames.size() && monotonic() < until) {
    auto r = link.poll(0.1);
    got.insert(got.end(), r.feedback.begin(), r.feedback.end());
  }
  ASSERT_EQ(got.size(), frames.size() - 1);  // the short frame is not decoded
  size_t g = 0;
  for (const auto& [f, why] : frames) {
    if (why == E2EReason::kDlc) continue;
    EXPECT_EQ(got[g].reason, why) << f;
    EXPECT_EQ(got[g].usable(), why == E2EReason::kOk) << f;
    ++g;
  }
  const CanLinkStats& s = link.stats();
  std::printf("gateway e2e: %s\n", statsJson(s).c_str());
  EXPECT_EQ(s.rx_rejected, 7u);
  for (uint64_t n : {s.rx_rejected_dlc, s.rx_rejected_crc, s.rx_rejected_reserved, s.rx_rejected_range,
                     s.rx_rejected_repeated, s.rx_rejected_stale, s.rx_rejected_skipped})
    EXPECT_EQ(n, 1u);
  ASSERT_TRUE(link.latestFeedback());
  EXPECT_NEAR(link.latestFeedback()->values.measured[0], 0.12, kHalfLsb);
  const auto reports = link.takeReports();
  ASSERT_FALSE(reports.empty());
  EXPECT_EQ(reports[0].rfind("CAN ACT_FB rejected (repeated)", 0), 0u) << reports[0];
}

// End-to-end protection at the servo end: while scv-fin-servo runs (lockstep, ideal servo), FIN_CMD
// frames from cansend with a repeated, stale or skipped counter, an out-of-range deflection with a
// valid CRC, a reserved bit or ACT_FB's data ID are never applied: each answer keeps the last good
// position and carries CmdRejected and the reason; the next real command is accepted. Counted per
// reason in the servo's --stats file and logged.
TEST(GuestE2E, ServoRejectsInjectedCommandsAndKeepsTheLastGoodOne) {
  Background servo(
      "scv-fin-servo --iface vcan0 --tau 0 --rate 0 --travel 0 --command-timeout 60 --stats servo.json "
      "2> servo.err");
  GatewayCanLink link(linkConfig(), "");
  ASSERT_TRUE(link.ifaceUp()) << link.lastError();
  const CanProtocol& p = link.protocol();
  int warmup = 0;
  for (; warmup < 100; ++warmup) {
    link.sendFinCommand(0, Vec2(0.2, 0.0));
    if (!link.poll(0.1).feedback.empty()) break;
  }
  ASSERT_LT(warmup, 100) << "fin servo never answered";
  link.poll(0.05);
  // The last good command: 0.2 rad with counter c.
  ASSERT_TRUE(link.sendFinCommand(0.008, Vec2(0.2, 0.0)).sent);
  const uint8_t c = static_cast<uint8_t>((warmup + 1) & 0x0F);
  auto r0 = link.poll(0.5);
  ASSERT_EQ(r0.feedback.size(), 1u);
  EXPECT_EQ(r0.feedback[0].values.cmd_counter_echo, c);
  EXPECT_NEAR(r0.feedback[0].values.measured[0], 0.2, kHalfLsb);

  auto cmd = [&](double u, int counter) {
    return p.encodeFinCommand(Vec2(u, 0.0), static_cast<uint8_t>(counter & 0x0F));
  };
  CanFrame wild = cmd(0.0, c + 1);
  wild.data[0] = 0xFF;
  wild.data[1] = 0x7F;  // raw 0x7FFF = 3.28 rad
  p.sealCrc(wild);
  CanFrame reserved = cmd(0.6, c + 1);
  reserved.data[5] |= 0x01;  // bit 40
  p.sealCrc(reserved);
  CanFrame other_id = cmd(0.6, c + 1);
  other_id.data[7] = e2eCrc(p.feedbackDataId(), other_id.data.data(), 7);
  const std::vector<std::pair<CanFrame, E2EReason>> injected = {
      {cmd(0.6, c), E2EReason::kRepeated}, {cmd(0.6, c - 3), E2EReason::kStale}, {cmd(0.6, c + 5), E2EReason::kSkipped},
      {wild, E2EReason::kRange},           {reserved, E2EReason::kReserved},     {other_id, E2EReason::kCrc}};
  for (const auto& [f, why] : injected) {
    ASSERT_EQ(sh("cansend vcan0 " + formatFrame(f)), 0);
    const CanPollResult r = link.poll(1.0);
    ASSERT_EQ(r.feedback.size(), 1u) << reasonName(why);
    const ActuatorFeedbackValues& a = r.feedback[0].values;
    EXPECT_TRUE(a.status.cmd_rejected) << reasonName(why);
    EXPECT_EQ(a.cmd_reject_reason, why) << reasonName(why);
    EXPECT_EQ(a.cmd_counter_echo, c) << reasonName(why);  // still the last good command's
    EXPECT_NEAR(a.measured[0], 0.2, kHalfLsb) << reasonName(why);
  }
  // 300 random FIN_CMD frames from cangen (the issue: one such frame used to be applied): none is.
  Background gen("cangen vcan0 -I 110 -L 8 -D r -n 300 -g 4");
  size_t answers = 0, moved = 0;
  const double gen_until = monotonic() + 30.0;
  while (monotonic() < gen_until) {
    const CanPollResult r = link.poll(0.5);
    for (const auto& a : r.feedback) {
      ++answers;
      if (!a.values.status.cmd_rejected || a.values.cmd_counter_echo != c ||
          std::abs(a.values.measured[0] - 0.2) > kHalfLsb)
        ++moved;
    }
    if (!gen.running() && r.feedback.empty()) break;
  }
  std::printf("cangen: %zu answers to random FIN_CMD frames, %zu not a rejection at the last good position\n", answers,
              moved);
  EXPECT_GE(answers, 270u);  // every frame the servo read was answered (a few may be lost under TCG)
  EXPECT_EQ(moved, 0u);
  // The next real command (counter c + 1) is in sequence with the last accepted one: applied.
  ASSERT_TRUE(link.sendFinCommand(0.016, Vec2(0.3, 0.0)).sent);
  const CanPollResult r1 = link.poll(1.0);
  ASSERT_EQ(r1.feedback.size(), 1u);
  EXPECT_FALSE(r1.feedback[0].values.status.cmd_rejected);
  EXPECT_EQ(r1.feedback[0].values.cmd_reject_reason, E2EReason::kOk);
  EXPECT_EQ(r1.feedback[0].values.cmd_counter_echo, (c + 1) & 0x0F);
  EXPECT_NEAR(r1.feedback[0].values.measured[0], 0.3, kHalfLsb);
  EXPECT_EQ(servo.stop(SIGTERM), 0);
  const std::string stats = readFile("servo.json");
  const std::string err = readFile("servo.err");
  std::printf("servo e2e: %s\n", stats.c_str());
  // the six injected ones once each, and every random frame the servo answered
  EXPECT_EQ(jsonField(stats, "rejected"), static_cast<long>(6 + answers)) << stats;
  for (const char* k : {"rejected_repeated", "rejected_stale", "rejected_skipped", "rejected_range",
                        "rejected_reserved", "rejected_crc"})
    EXPECT_GE(jsonField(stats, k), 1) << k << " in " << stats;
  EXPECT_GE(jsonField(stats, "rejected_crc"), static_cast<long>(answers * 9 / 10)) << stats;  // random: mostly CRC
  EXPECT_EQ(jsonField(stats, "rejected_dlc"), 0) << stats;
  EXPECT_NE(
      err.find("scv-fin-servo: CAN FIN_CMD rejected (repeated); 1 rejected so far; the last accepted command is kept"),
      std::string::npos)
      << err;
}

// Safe behaviour of the servo (real time): rejected commands keep the last accepted one in force
// (the position moves towards it, never to the rejected value); after command_timeout_s without an
// accepted command the servo sets CmdTimeout and holds its position.
TEST(GuestE2E, RealTimeServoKeepsTheLastGoodCommandThenHoldsAtTheTimeout) {
  Background servo(
      "scv-fin-servo --iface vcan0 --mode realtime --period 0.008 --tau 0.1 --rate 0 --travel 0 "
      "--command-timeout 0.3 2> servo.err");
  GatewayCanLink link(linkConfig(), "");
  ASSERT_TRUE(link.ifaceUp());
  double until = monotonic() + 10.0;
  while (link.poll(0.1).feedback.empty() && monotonic() < until) {
  }
  // Good commands towards 0.3 rad for ~40 ms, then only a repeated (rejected) frame asking 0.8 rad.
  for (int k = 0; k < 5; ++k) {
    link.sendFinCommand(0.008 * k, Vec2(0.3, 0.0));
    sleepSeconds(0.008);
  }
  const CanFrame repeated = link.protocol().encodeFinCommand(Vec2(0.8, 0.0), 4);  // the last good counter again
  auto raw = makeSocketCanSocket();
  ASSERT_EQ(raw->open("vcan0"), 0);
  std::vector<ActuatorFeedback> got;
  const double t_end = monotonic() + 1.0;
  while (monotonic() < t_end) {
    raw->send(repeated);
    auto r = link.poll(0.02);
    got.insert(got.end(), r.feedback.begin(), r.feedback.end());
  }
  ASSERT_GT(got.size(), 40u);
  bool saw_reject = false, saw_timeout = false;
  double held = 0;
  int held_frames = 0;
  for (const auto& f : got) {
    const auto& v = f.values;
    EXPECT_LE(v.measured[0], 0.3 + kHalfLsb);  // never towards the rejected 0.8
    if (v.status.cmd_rejected) {
      saw_reject = true;
      EXPECT_EQ(v.cmd_reject_reason, E2EReason::kRepeated);
    }
    if (v.status.cmd_timeout) {
      if (!saw_timeout) held = v.measured[0];
      saw_timeout = true;
      EXPECT_NEAR(v.measured[0], held, kHalfLsb);  // held where it was
      ++held_frames;
    }
  }
  std::printf("real-time servo under rejected commands: %zu frames, held at %.4f rad for %d frames\n", got.size(), held,
              held_frames);
  EXPECT_TRUE(saw_reject);
  EXPECT_TRUE(saw_timeout);
  EXPECT_GT(held_frames, 20);
  EXPECT_GT(held, 0.05);  // it had moved towards the last good command before the timeout
  EXPECT_EQ(servo.stop(SIGTERM), 0);
  EXPECT_NE(readFile("servo.err").find("command timeout, position held"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Real controller drivers (hw.list; run-in-guest.sh --can-controllers 2): can0 and can1 are qemu's
// emulated Kvaser PCIcanx (SJA1000, driver kvaser_pci + sja1000 + can-dev) on one emulated bus,
// freshly probed before each group: down, no bit timing.

namespace {

std::string ipDetails(const std::string& iface) {
  sh(std::string(kIp) + " -details -statistics link show dev " + iface + " > ipd.txt 2>&1");
  return slurp("ipd.txt");
}

uint64_t ifaceCounter(const std::string& iface, const std::string& counter) {
  std::ifstream in("/sys/class/net/" + iface + "/statistics/" + counter);
  uint64_t v = 0;
  in >> v;
  return v;
}

CanLinkConfig hwConfig(const std::string& iface = "can0") {
  CanLinkConfig c = linkConfig(iface);
  c.bitrate = 500000;
  c.restart_ms = 100;
  return c;
}

}  // namespace

// The gateway link's set-up of a real controller (can.bitrate, can.restart_ms): a down, unconfigured
// SJA1000 is brought up at 500 kbit/s with restart-ms 100, error-active.
TEST(GuestHw, LinkSetsUpADownUnconfiguredController) {
  std::string d = ipDetails("can0");
  ASSERT_NE(d.find("can state STOPPED"), std::string::npos) << d;
  ASSERT_EQ(d.find("bitrate"), std::string::npos) << d;
  // unconfigured: the kernel refuses to bring it up without bit timing
  EXPECT_NE(sh(std::string(kIp) + " link set dev can0 up 2>/dev/null"), 0);
  GatewayCanLink link(hwConfig(), "");
  EXPECT_EQ(link.setupReport(), std::string("can0: set up with '") + kIp + " link set dev can0 up'")
      << link.setupReport();
  EXPECT_TRUE(link.ifaceUp()) << link.lastError();
  d = ipDetails("can0");
  EXPECT_NE(d.find("can state ERROR-ACTIVE"), std::string::npos) << d;
  EXPECT_NE(d.find("restart-ms 100"), std::string::npos) << d;
  EXPECT_NE(d.find("bitrate 500000 "), std::string::npos) << d;
  EXPECT_NE(d.find("parentbus pci"), std::string::npos) << d;  // a PCI controller, not vcan
  EXPECT_TRUE(link.sendFinCommand(0, Vec2(0.1, 0)).sent);
}

// What qemu's SJA1000 emulation does without a second node (hw/net/can/can_sja1000.c): every
// transmission completes at once, acknowledged or not. So the gateway alone on the bus (can1 down,
// nobody to ACK) never sees the ACK errors a real bus gives (error-warning after 12 frames,
// error-passive after 16): no error frame, the controller stays error-active with both error
// counters 0, every frame is "sent". This pins the emulation's limit: if qemu ever emulates ACK
// errors this test fails and docs/can.md must be updated (the link's handling of the error frames
// is tested on vcan by the errors group).
TEST(GuestHw, AloneOnTheEmulatedBusEveryFrameCompletesWithoutErrorFrames) {
  GatewayCanLink link(hwConfig(), "alone.log");
  ASSERT_TRUE(link.ifaceUp()) << link.setupReport() << " " << link.lastError();
  std::string d = ipDetails("can1");
  ASSERT_EQ(d.find("UP"), std::string::npos) << d;  // can1 stays down: no node to acknowledge
  const uint64_t tx0 = ifaceCounter("can0", "tx_packets");
  for (int k = 0; k < 200; ++k) {
    ASSERT_TRUE(link.sendFinCommand(0.008 * k, Vec2(0.05, 0.01)).sent) << k;
    link.poll(0.002);
  }
  sleepSeconds(0.2);
  link.poll();
  const CanLinkStats& s = link.stats();
  d = ipDetails("can0");
  std::printf("alone on the bus: sent %llu, error frames %llu, bus state %s, can0 tx_packets %llu\n%s",
              (unsigned long long)s.tx_commands, (unsigned long long)s.rx_error_frames, s.bus_state.c_str(),
              (unsigned long long)(ifaceCounter("can0", "tx_packets") - tx0), d.c_str());
  EXPECT_EQ(s.tx_commands, 200u);
  EXPECT_EQ(s.tx_dropped_enobufs + s.tx_failed_down + s.tx_failed_other, 0u);
  EXPECT_EQ(ifaceCounter("can0", "tx_packets") - tx0, 200u);  // the driver's TX-complete interrupts
  EXPECT_EQ(s.rx_error_frames, 0u);
  EXPECT_EQ(s.bus_state, "error-active");
  EXPECT_NE(d.find("can state ERROR-ACTIVE (berr-counter tx 0 rx 0)"), std::string::npos) << d;
  EXPECT_EQ(ifaceCounter("can1", "rx_packets"), 0u);  // a controller in reset mode receives nothing
}

// The emulated controller never reaches bus-off, so the restart paths cannot be exercised; what the
// kernel does with a manual restart is (can_restart_now): refused with EINVAL while restart-ms is
// set (the gateway's can0, restart-ms 100: the automatic restart owns it), with EBUSY while not
// bus-off (can1, restart-ms 0, error-active). Taking the controller down and up (the socket side of
// a bus-off recovery) is exercised: the gateway loses the interface (ENETDOWN), counts it, recovers
// onto the same configuration (bit rate and restart-ms kept by the driver), and every frame the
// kernel took reaches can1.
TEST(GuestHw, RestartRefusedWhileErrorActiveDownUpRecoversWithItsConfiguration) {
  ASSERT_EQ(sh(std::string(kIp) + " link set dev can1 type can bitrate 500000 && " + kIp + " link set dev can1 up"), 0);
  GatewayCanLink link(hwConfig(), "downup.log");
  ASSERT_TRUE(link.ifaceUp()) << link.setupReport() << " " << link.lastError();
  EXPECT_NE(sh(std::string(kIp) + " link set dev can0 type can restart 2> restart0.err"), 0);
  EXPECT_NE(slurp("restart0.err").find("Invalid argument"), std::string::npos) << slurp("restart0.err");
  EXPECT_NE(sh(std::string(kIp) + " link set dev can1 type can restart 2> restart1.err"), 0);
  EXPECT_NE(slurp("restart1.err").find("Device or resource busy"), std::string::npos) << slurp("restart1.err");
  auto rx = makeSocketCanSocket();
  ASSERT_EQ(rx->open("can1"), 0);
  uint64_t on_can1 = 0, after_up = 0;
  Period period(0.008);
  for (int k = 0; k < 150; ++k) {
    if (k == 40) {
      ASSERT_EQ(sh(std::string(kIp) + " link set dev can0 down"), 0);
    }
    if (k == 80) {
      ASSERT_EQ(sh(std::string(kIp) + " link set dev can0 up"), 0);
    }
    link.sendFinCommand(0.008 * k, Vec2(0.05, 0.01));
    link.poll();
    if (k == 60) {
      EXPECT_FALSE(link.ifaceUp());
      EXPECT_EQ(link.lastError().rfind("CAN interface can0: interface is down", 0), 0u) << link.lastError();
    }
    CanFrame f;
    while (rx->receive(f, 0) == 0)
      if (f.id == link.protocol().finCommandId()) {
        ++on_can1;
        after_up += k > 80;
      }
    period.wait();
  }
  sleepSeconds(0.1);
  CanFrame f;
  while (rx->receive(f, 0) == 0) on_can1 += f.id == link.protocol().finCommandId();
  const CanLinkStats& s = link.stats();
  const std::string d = ipDetails("can0");
  std::printf("down/up: down events %llu, recoveries %llu, failed (down) %llu, sent %llu, on can1 %llu\n%s",
              (unsigned long long)s.iface_down_events, (unsigned long long)s.iface_recoveries,
              (unsigned long long)s.tx_failed_down, (unsigned long long)s.tx_commands, (unsigned long long)on_can1,
              d.c_str());
  EXPECT_EQ(s.iface_down_events, 1u);
  EXPECT_EQ(s.iface_recoveries, 1u);
  EXPECT_TRUE(link.ifaceUp());
  EXPECT_GT(s.tx_failed_down, 30u);
  EXPECT_EQ(on_can1, s.tx_commands);  // every frame the kernel took crossed the bus
  EXPECT_GT(after_up, 60u);
  EXPECT_EQ(s.rx_error_frames, 0u);
  EXPECT_EQ(s.bus_state, "error-active");
  EXPECT_NE(d.find("can state ERROR-ACTIVE"), std::string::npos) << d;
  EXPECT_NE(d.find("bitrate 500000 "), std::string::npos) << d;
  EXPECT_NE(d.find("restart-ms 100"), std::string::npos) << d;
}
