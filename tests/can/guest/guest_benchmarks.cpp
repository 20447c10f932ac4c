// Google Benchmark of the CAN path through a real kernel (vcan in the qemu guest; not run on the
// host). Run: tests/can/qemu/run-in-guest.sh --tests tests/can/guest/bench.list ... (docs/performance.md).
#include <benchmark/benchmark.h>

#include "guest_support.hpp"
#include "scv/can/gateway_link.hpp"

using namespace scv::can;
using namespace scv::can::guest;

namespace {
CanLinkConfig linkConfig() {
  CanLinkConfig c;
  c.enabled = true;
  c.iface = "vcan0";
  c.dbc_path = std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc";
  c.heartbeat_period_s = 0;
  return c;
}
}  // namespace

// One frame from one raw socket to another through the kernel's CAN core and vcan.
static void BM_VcanFrameSocketToSocket(benchmark::State& st) {
  auto tx = makeSocketCanSocket(), rx = makeSocketCanSocket();
  if (tx->open("vcan0") || rx->open("vcan0")) {
    st.SkipWithError("cannot open vcan0");
    return;
  }
  CanFrame f;
  f.id = 0x110;
  f.dlc = 8;
  for (auto _ : st) {
    if (tx->send(f) != 0) st.SkipWithError("send failed");
    CanFrame got;
    if (rx->receive(got, 1000) != 0) st.SkipWithError("nothing received");
  }
}
BENCHMARK(BM_VcanFrameSocketToSocket)->UseRealTime();

// One lockstep control step over the bus: FIN_CMD out, scv-fin-servo steps its model, ACT_FB back.
static void BM_GatewayServoRoundTrip(benchmark::State& st) {
  Background servo("scv-fin-servo --iface vcan0 2>/dev/null");
  GatewayCanLink link(linkConfig(), "");
  for (int i = 0; i < 100 && link.poll(0.1).feedback.empty(); ++i) link.sendFinCommand(0, Vec2::Zero());
  link.poll(0.05);
  const uint64_t timeouts_before = link.stats().feedback_timeouts;
  long k = 0;
  for (auto _ : st) {
    link.sendFinCommand(0.008 * k++, Vec2(0.1, -0.03));
    if (link.poll(0.5).feedback.size() != 1) st.SkipWithError("no single answer");
  }
  st.counters["feedback_timeouts"] = static_cast<double>(link.stats().feedback_timeouts - timeouts_before);
  servo.stop();
}
BENCHMARK(BM_GatewayServoRoundTrip)->UseRealTime()->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
