// The mpc's structured residual (scv/faults/structured_residual.hpp, docs/faults.md "Fault
// isolation"): a sensor step is reported as `sensor_residual` on its channel and attributed to the
// sensor fault; plant faults stay `model_residual` and are attributed as before; noise alone
// isolates nothing.
//  - the residual of a bias step against the nominal prediction follows the one-step map, checked
//    against a matrix exponential computed here (Taylor series), and the structured residual
//    names the channel where the plain monitor names another;
//  - in the closed loop (InProcessLoop, the mpc's own MpcTick) the faults-demo depth bias and a
//    pitch bias are attributed within persist_samples of their onset, a force pulse stays the
//    plant's (also during a depth bias), and a noisy fault-free run isolates nothing.
#include <gtest/gtest.h>

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "scv/faults/detectors.hpp"
#include "scv/faults/fault_schedule.hpp"
#include "scv/faults/structured_residual.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"
#include "scv/model/lpv.hpp"
#include "scv/model/plant.hpp"

using namespace scv::faults;
using scv::model::Vec4;

namespace {

const std::string kScenarios = std::string(SCV_SOURCE_DIR) + "/config/scenarios/";
constexpr double kEps = 1e-9;

// e^{M} by its Taylor series (||M|| is ~0.5 here: 40 terms are exact to rounding), independent of
// scv_model's augmented-matrix exponential.
scv::model::Mat4 expTaylor(const scv::model::Mat4& M) {
  scv::model::Mat4 sum = scv::model::Mat4::Identity(), term = scv::model::Mat4::Identity();
  for (int n = 1; n < 40; ++n) {
    term = term * M / n;
    sum += term;
  }
  return sum;
}

std::vector<Detection> withSignal(const std::vector<Detection>& ds, DetectionSignal s) {
  std::vector<Detection> out;
  for (const auto& d : ds)
    if (d.signal == s) out.push_back(d);
  return out;
}

std::string describe(const std::vector<Detection>& ds) {
  std::string s;
  for (const auto& d : ds) s += std::to_string(d.t_s) + " " + d.benchText() + "\n";
  return s;
}

// A scenario with its faults replaced by `faults_yaml` (the in-process loop applies sensor,
// actuator and plant faults only).
scv::hil::Scenario withFaults(const std::string& file, const std::string& faults_yaml,
                              const std::vector<std::string>& sets = {}) {
  scv::hil::Scenario s = scv::hil::loadScenario(kScenarios + file, sets);
  s.faults = YAML::Load(faults_yaml);
  return s;
}

// The run of the closed loop, and a StructuredResidual fed beside the mpc's exactly as MpcTick
// feeds its own (accepted estimates; the command of each step), for its counts.
struct LoopRun {
  std::vector<Detection> detections;
  std::vector<LedgerEntry> ledger;
  std::vector<Detection> unattributed;
  StructuredResidual::Counts counts;
  Vec4 max_residual = Vec4::Zero();
  const LedgerEntry* entry(const std::string& id) const {
    for (const auto& e : ledger)
      if (e.spec.id == id) return &e;
    return nullptr;
  }
};

LoopRun runLoop(const scv::hil::Scenario& s) {
  scv::hil::InProcessLoop loop(s);
  const ResidualMonitorConfig cfg = scv::hil::readBenchSettings(s).residual;
  StructuredResidual beside(s.vehicle_params, s.control_period_s, scv::hil::controllerContext(s).model.d, cfg);
  LoopRun run;
  loop.run([&](const scv::hil::TickRecord& r) {
    if (!r.control_step || !r.estimate.accepted) return;
    const Vec4 x = scv::hil::stateFromReading(r.sensor);
    beside.check(r.t, r.control_index, x);
    if (beside.lastResidual()) run.max_residual = run.max_residual.cwiseMax(beside.lastResidual()->cwiseAbs());
    beside.record(r.control_index, x, r.command.u);
  });
  run.detections = loop.detections();
  run.ledger = loop.faultLedger().entries();
  run.unattributed = loop.faultLedger().unattributed();
  run.counts = beside.counts();
  return run;
}

}  // namespace

// The vehicle at rest at trim (its true state stays 0: the trim cancels gravity), a bias D on q
// from step k0: the nominal residual is D e_q at the onset and D (I - A) e_q after it (q is not in
// the planing state, so every prediction stays inside the cavity, where Ad = 0), A = e^{A0 T}. The
// plain monitor reports the propagation on a channel the sensor fault is not on (q drives w and
// theta); the structured residual reports q within persist_samples of the onset,
// estimates D, and its residual on the compensated readings is the fault-free one again.
TEST(SensorStepSignature, BiasStepFollowsTheOneStepMapAndIsIsolatedOnItsChannel) {
  const scv::hil::Scenario s = scv::hil::loadScenario(kScenarios + "step.yaml");
  const auto model = scv::hil::controllerContext(s).model;
  const scv::model::LpvModel lpv = scv::model::buildLpvModel(s.vehicle_params);
  const scv::model::Mat4 A = expTaylor(lpv.A0 * model.T);
  const ResidualMonitorConfig cfg;
  const double D = 0.5;  // rad/s, 5x the q threshold
  const long k0 = 10;
  OneStepPrediction nominal(s.vehicle_params, model.T, model.d);
  ResidualMonitor plain(cfg);
  StructuredResidual structured(s.vehicle_params, model.T, model.d, cfg);
  std::vector<Detection> plain_d, structured_d;
  const Vec4 e_q(0.0, 0.0, 0.0, 1.0);
  const Vec4 after = D * (Vec4(e_q) - A * e_q);
  for (long k = 0; k < 30; ++k) {
    const double t = k * model.T;
    const Vec4 y = k >= k0 ? Vec4(D * e_q) : Vec4(Vec4::Zero());
    if (k > model.d) {
      const auto p = nominal.predictionFor(k);
      ASSERT_TRUE(p.has_value()) << "step " << k;  // inside the cavity throughout
      const Vec4 r = y - *p;
      const Vec4 expected = k < k0 ? Vec4(Vec4::Zero()) : k == k0 ? Vec4(D * e_q) : after;
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(r[c], expected[c], 1e-9) << "step " << k << " channel " << c;
      if (auto d = plain.update(t, toArray(y), toArray(*p))) plain_d.push_back(*d);
    }
    if (auto d = structured.check(t, k, y)) structured_d.push_back(*d);
    if (k > k0 + cfg.persist_samples) {
      ASSERT_TRUE(structured.lastResidual().has_value()) << "step " << k;
      EXPECT_LT(structured.lastResidual()->cwiseAbs().maxCoeff(), 1e-9) << "step " << k;
    }
    nominal.record(k, y, model.u_trim);
    structured.record(k, y, model.u_trim);
  }
  // the propagation is over threshold on other channels than q (q drives theta and w), where the
  // plain monitor reports it: the channel of the largest ratio
  int worst = 0;
  for (int c = 1; c < 4; ++c)
    if (std::abs(after[c]) / cfg.threshold[c] > std::abs(after[worst]) / cfg.threshold[worst]) worst = c;
  EXPECT_NE(worst, 3);
  EXPECT_GT(std::abs(after[worst]), cfg.threshold[worst]);
  ASSERT_EQ(plain_d.size(), 1u) << describe(plain_d);
  EXPECT_EQ(plain_d[0].signal, DetectionSignal::kModelResidual);
  EXPECT_EQ(plain_d[0].subject, sensorChannels()[worst]);
  ASSERT_EQ(structured_d.size(), 1u) << describe(structured_d);
  EXPECT_EQ(structured_d[0].signal, DetectionSignal::kSensorResidual);
  EXPECT_EQ(structured_d[0].subject, "q");
  EXPECT_NEAR(structured_d[0].t_s, (k0 + cfg.persist_samples - 1) * model.T, kEps);
  EXPECT_NEAR(structured.offsets()[3], D, 1e-9);
  for (int c = 0; c < 3; ++c) EXPECT_EQ(structured.offsets()[c], 0.0);
  EXPECT_EQ(structured.counts().opened, 1);
  EXPECT_EQ(structured.counts().confirmed, 1);
}

// One sample of z off by 5 cm (a spike: the reading comes back) opens the hypothesis at its onset
// and is rejected at the next sample, where the departure from the dedicated prediction is gone:
// no sensor step is reported and no offset stays.
TEST(SensorStepSignature, ASpikeThatComesBackIsNotASensorStep) {
  const scv::hil::Scenario s = scv::hil::loadScenario(kScenarios + "step.yaml");
  const auto model = scv::hil::controllerContext(s).model;
  StructuredResidual structured(s.vehicle_params, model.T, model.d);
  std::vector<Detection> found;
  for (long k = 0; k < 30; ++k) {
    const Vec4 y = k == 10 ? Vec4(0.05, 0.0, 0.0, 0.0) : Vec4(Vec4::Zero());
    if (auto d = structured.check(k * model.T, k, y)) found.push_back(*d);
    structured.record(k, y, model.u_trim);
  }
  EXPECT_EQ(structured.counts().opened, 1);
  EXPECT_EQ(structured.counts().rejected, 1);
  EXPECT_EQ(structured.counts().confirmed, 0);
  EXPECT_TRUE(withSignal(found, DetectionSignal::kSensorResidual).empty()) << describe(found);
  EXPECT_EQ(structured.offsets(), Vec4(Vec4::Zero()));
}

// faults-demo.yaml's depth bias (its own entry, read from the file) in the closed loop: reported on
// z within persist_samples of its onset and of its end, attributed to the bias; the fake wall
// contact of the biased z(k) - z(k-d) raises no model residual, nothing is left unattributed.
TEST(FaultIsolation, FaultsDemoDepthBiasIsAttributedToTheBias) {
  const std::string path = kScenarios + "faults-demo.yaml";
  const scv::hil::Scenario demo = scv::hil::loadScenario(path);
  YAML::Node only(YAML::NodeType::Sequence);
  for (const auto& f : demo.faults)
    if (f["id"] && f["id"].as<std::string>() == "bias-z") only.push_back(f);
  ASSERT_EQ(only.size(), 1u);
  const FaultSpec bias = parseFaults(only, path).at(0);
  scv::hil::Scenario s = scv::hil::loadScenario(path, {"duration_s=2.0"});
  s.faults = only;
  const LoopRun run = runLoop(s);
  const ResidualMonitorConfig cfg = scv::hil::readBenchSettings(s).residual;
  const double T = s.control_period_s, window = (cfg.persist_samples - 1) * T;
  const LedgerEntry* e = run.entry("bias-z");
  ASSERT_TRUE(e && e->detected_at_s) << describe(run.detections);
  EXPECT_GE(*e->detected_at_s, bias.start_s - kEps);
  EXPECT_LE(*e->detected_at_s, bias.start_s + window + kEps);
  std::printf("faults-demo bias-z (%g m): detected at %.3f s\n", bias.params.at("offset"), *e->detected_at_s);
  const auto sensor = withSignal(run.detections, DetectionSignal::kSensorResidual);
  ASSERT_EQ(sensor.size(), 2u) << describe(run.detections);  // its onset and its end
  for (const auto& d : sensor) EXPECT_EQ(d.subject, "z");
  EXPECT_NE(sensor[0].reaction.find("+0.05 m"), std::string::npos) << sensor[0].reaction;
  EXPECT_NE(sensor[1].reaction.find("back to nominal"), std::string::npos) << sensor[1].reaction;
  ASSERT_TRUE(e->cleared_at_s);
  EXPECT_GE(sensor[1].t_s, *e->cleared_at_s - kEps);
  EXPECT_LE(sensor[1].t_s, *e->cleared_at_s + window + kEps);
  EXPECT_TRUE(withSignal(run.detections, DetectionSignal::kModelResidual).empty()) << describe(run.detections);
  EXPECT_TRUE(run.unattributed.empty()) << describe(run.unattributed);
}

// A pitch bias of 0.01 rad (5x the theta threshold): reported on theta, not on z, where the
// plain monitor would see it (z is predicted from theta: -V T D = 6 mm per step, 3x its threshold).
TEST(FaultIsolation, PitchBiasIsAttributedOnItsChannel) {
  const LoopRun run = runLoop(withFaults(
      "faults-demo.yaml",
      "[{id: bias-theta, kind: sensor.bias, target: theta, start_s: 1.0, duration_s: 0.5, params: {offset: 0.01}}]",
      {"duration_s=2.0"}));
  const LedgerEntry* e = run.entry("bias-theta");
  ASSERT_TRUE(e && e->detected_at_s) << describe(run.detections);
  EXPECT_GE(*e->detected_at_s, 1.0 - kEps);
  EXPECT_LE(*e->detected_at_s, 1.0 + 2 * 0.008 + kEps);
  std::printf("theta bias (0.01 rad): detected at %.3f s\n", *e->detected_at_s);
  const auto sensor = withSignal(run.detections, DetectionSignal::kSensorResidual);
  ASSERT_EQ(sensor.size(), 2u) << describe(run.detections);
  for (const auto& d : sensor) EXPECT_EQ(d.subject, "theta");
  EXPECT_TRUE(withSignal(run.detections, DetectionSignal::kModelResidual).empty()) << describe(run.detections);
  EXPECT_TRUE(run.unattributed.empty()) << describe(run.unattributed);
}

// plant.force_pulse with its defaults at 0.8 s: its onset is on w alone, so a w sensor step is
// tested and rejected (the force keeps pushing w: the departure grows), and the pulse is
// attributed to the plant by the model residual at the time docs/faults.md gives (0.824 s), with
// no sensor_residual. The same pulse during the faults-demo depth bias: each fault gets its own
// signal, neither the other's.
TEST(FaultIsolation, PlantForcePulseStaysAPlantFault) {
  const LoopRun run =
      runLoop(withFaults("step.yaml", "[{id: pulse, kind: plant.force_pulse, target: plant, start_s: 0.8}]"));
  const LedgerEntry* e = run.entry("pulse");
  ASSERT_TRUE(e && e->detected_at_s) << describe(run.detections);
  EXPECT_NEAR(*e->detected_at_s, 0.824, kEps);
  ASSERT_EQ(run.detections.size(), 1u) << describe(run.detections);
  EXPECT_EQ(run.detections[0].signal, DetectionSignal::kModelResidual);
  EXPECT_GE(run.counts.opened, 1);
  EXPECT_EQ(run.counts.confirmed, 0);
  EXPECT_TRUE(run.unattributed.empty()) << describe(run.unattributed);

  const LoopRun both = runLoop(
      withFaults("faults-demo.yaml",
                 "[{id: bias-z, kind: sensor.bias, target: z, start_s: 1.0, duration_s: 0.5, params: {offset: 0.05}},"
                 " {id: pulse, kind: plant.force_pulse, target: plant, start_s: 1.2}]",
                 {"duration_s=2.0"}));
  const LedgerEntry* b = both.entry("bias-z");
  const LedgerEntry* p = both.entry("pulse");
  ASSERT_TRUE(b && b->detected_at_s && p && p->detected_at_s) << describe(both.detections);
  EXPECT_LE(*b->detected_at_s, 1.016 + kEps);
  EXPECT_NEAR(*p->detected_at_s, 1.224, kEps);  // the same 3 steps after the first effect
  for (const auto& r : b->reacted) EXPECT_EQ(r.find("model residual on"), std::string::npos) << r;
  for (const auto& r : p->reacted) EXPECT_EQ(r.find("sensor step"), std::string::npos) << r;
  EXPECT_TRUE(both.unattributed.empty()) << describe(both.unattributed);
}

// plant.radius_step during the step's transient: the residual is on w and q at once (the
// changed cavity's planing force), no sensor hypothesis is even opened; attributed as before.
TEST(FaultIsolation, CavityRadiusStepStaysAPlantFault) {
  const LoopRun run = runLoop(
      withFaults("step.yaml", "[{id: radius, kind: plant.radius_step, target: plant, start_s: 0.04, duration_s: 0.3}]",
                 {"duration_s=1.0"}));
  const LedgerEntry* e = run.entry("radius");
  ASSERT_TRUE(e && e->detected_at_s) << describe(run.detections);
  EXPECT_NEAR(*e->detected_at_s, 0.064, kEps);
  EXPECT_TRUE(withSignal(run.detections, DetectionSignal::kSensorResidual).empty()) << describe(run.detections);
  EXPECT_EQ(run.counts.confirmed, 0);
}

// White sensor noise on every channel, thresholds set by docs/faults.md's rule: k standard
// deviations of each channel's residual, sqrt(sigma_i^2 + sum_j (A_ij sigma_j)^2). With k = 3.5
// single samples over threshold do occur (the test asserts the hypothesis was exercised), and
// none is taken for a sensor step over 10 s; the faults-demo depth bias under the same noise is
// still isolated, on z, with its size estimated to within the noise.
TEST(FaultIsolation, NoiseAloneIsolatesNothing) {
  const std::array<double, 4> sigma{2e-4, 4e-3, 2e-4, 1e-2};
  const scv::hil::Scenario base = scv::hil::loadScenario(kScenarios + "step.yaml");
  const auto model = scv::hil::controllerContext(base).model;
  const scv::model::LpvModel lpv = scv::model::buildLpvModel(base.vehicle_params);
  const scv::model::Mat4 Ak = expTaylor(lpv.A0 * model.T);
  std::vector<std::string> sets{"duration_s=10.0"};
  std::array<double, 4> sd{};
  for (int i = 0; i < 4; ++i) {
    double v = sigma[i] * sigma[i];
    for (int j = 0; j < 4; ++j) v += Ak(i, j) * sigma[j] * Ak(i, j) * sigma[j];
    sd[i] = std::sqrt(v);
    const std::string ch = sensorChannels()[i];
    char b[96];
    std::snprintf(b, sizeof b, "sensors.%s.noise_std=%.17g", ch.c_str(), sigma[i]);
    sets.push_back(b);
    std::snprintf(b, sizeof b, "bench.residual.threshold.%s=%.17g", ch.c_str(), 3.5 * sd[i]);
    sets.push_back(b);
  }
  const LoopRun quiet = runLoop(scv::hil::loadScenario(kScenarios + "step.yaml", sets));
  std::printf("noise: %d hypotheses opened, %d confirmed; max residual / sd: z %.2f w %.2f theta %.2f q %.2f\n",
              quiet.counts.opened, quiet.counts.confirmed, quiet.max_residual[0] / sd[0], quiet.max_residual[1] / sd[1],
              quiet.max_residual[2] / sd[2], quiet.max_residual[3] / sd[3]);
  EXPECT_GE(quiet.counts.opened, 1);  // exceedances happened: the test had something to reject
  EXPECT_EQ(quiet.counts.confirmed, 0);
  EXPECT_TRUE(withSignal(quiet.detections, DetectionSignal::kSensorResidual).empty()) << describe(quiet.detections);

  sets[0] = "duration_s=2.0";
  scv::hil::Scenario s = scv::hil::loadScenario(kScenarios + "step.yaml", sets);
  s.faults =
      YAML::Load("[{id: bias-z, kind: sensor.bias, target: z, start_s: 1.0, duration_s: 0.5, params: {offset: 0.05}}]");
  const LoopRun biased = runLoop(s);
  const LedgerEntry* e = biased.entry("bias-z");
  ASSERT_TRUE(e && e->detected_at_s) << describe(biased.detections);
  EXPECT_LE(*e->detected_at_s, 1.0 + 2 * 0.008 + kEps);
  const auto sensor = withSignal(biased.detections, DetectionSignal::kSensorResidual);
  ASSERT_FALSE(sensor.empty());
  EXPECT_EQ(sensor[0].subject, "z");
}
