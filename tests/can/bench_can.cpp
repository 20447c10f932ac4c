// Google Benchmark of the CAN library's per-frame costs on the host (no kernel involved: the link
// runs on the scripted socket, so this is the library's own overhead per control step).
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <fstream>
#include <sstream>

#include "fakes.hpp"
#include "scv/can/gateway_link.hpp"

using namespace scv::can;

namespace {
const std::string kDbcPath = std::string(SCV_CONFIG_DIR) + "/can/supercav.dbc";
const Dbc& dbc() {
  static const Dbc d = loadDbc(kDbcPath);
  return d;
}
}  // namespace

static void BM_Crc8SevenBytes(benchmark::State& st) {
  uint8_t d[7] = {1, 2, 3, 4, 5, 6, 7};
  for (auto _ : st) {
    benchmark::DoNotOptimize(crc8SaeJ1850(d, 7));
    d[0]++;
  }
}
BENCHMARK(BM_Crc8SevenBytes);

static void BM_EncodeFinCommand(benchmark::State& st) {
  const CanProtocol p(dbc());
  uint8_t k = 0;
  for (auto _ : st) {
    CanFrame f = p.encodeFinCommand(Vec2(0.1, -0.03), k++);
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_EncodeFinCommand);

static void BM_DecodeFeedback(benchmark::State& st) {
  const CanProtocol p(dbc());
  ActuatorFeedbackValues v;
  v.measured = Vec2(0.1, -0.03);
  const CanFrame f = p.encodeFeedback(v);
  for (auto _ : st) {
    FrameCheck chk;
    benchmark::DoNotOptimize(p.decodeFeedback(f, &chk));
  }
}
BENCHMARK(BM_DecodeFeedback);

static void BM_ParseProjectDbc(benchmark::State& st) {
  std::ifstream in(kDbcPath);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string text = ss.str();
  for (auto _ : st) benchmark::DoNotOptimize(parseDbc(text, kDbcPath));
}
BENCHMARK(BM_ParseProjectDbc)->Unit(benchmark::kMicrosecond);

static void BM_FormatAndParseLogLine(benchmark::State& st) {
  LogEntry e = parseLogLine("(1700000000.123456) vcan0 110#E803C0FE000003A2", "x");
  for (auto _ : st) benchmark::DoNotOptimize(parseLogLine(formatLogLine(e), "x"));
}
BENCHMARK(BM_FormatAndParseLogLine);

// One control step of the gateway: send FIN_CMD (+ heartbeat every 0.1 s), poll one ACT_FB.
static void BM_LinkControlStepOnFakeSocket(benchmark::State& st) {
  const bool with_log = st.range(0) != 0;
  test::FakeClock clock;
  test::FakeBus bus;
  CanLinkConfig c;
  c.dbc_path = kDbcPath;
  const std::string log = "/tmp/scv-bench-can-" + std::to_string(getpid()) + ".log";
  {
    GatewayCanLink link(c, with_log ? log : "", std::make_unique<test::FakeCanSocket>(bus), &clock);
    const CanFrame fb = link.protocol().encodeFeedback({});
    long k = 0;
    for (auto _ : st) {
      link.sendFinCommand(0.008 * k++, Vec2(0.1, -0.03));
      bus.rx.push_back({0, fb});
      benchmark::DoNotOptimize(link.poll());
      if (bus.sent.size() > 1024) bus.sent.clear();
    }
  }
  unlink(log.c_str());
}
BENCHMARK(BM_LinkControlStepOnFakeSocket)->Arg(0)->Arg(1)->ArgName("log");

BENCHMARK_MAIN();
