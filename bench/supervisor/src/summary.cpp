#include "scv/supervisor/summary.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "scv/dds/lockstep.hpp"
#include "scv/faults/ledger.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/reference.hpp"

namespace scv::supervisor {
using namespace scv::dds;

scv::hil::RunSummary computeSummary(const scv::hil::Scenario& s, Mode mode, std::vector<PlantTruth> truths,
                                    std::vector<ControlCommand> cmds, const std::vector<ActuatorState>& actuators) {
  std::sort(truths.begin(), truths.end(),
            [](const PlantTruth& a, const PlantTruth& b) { return a.header().seq() < b.header().seq(); });
  std::sort(cmds.begin(), cmds.end(),
            [](const ControlCommand& a, const ControlCommand& b) { return a.header().seq() < b.header().seq(); });
  // a communication fault may have duplicated samples (same seq) or dropped some: each once
  auto sameSeq = [](const auto& a, const auto& b) { return a.header().seq() == b.header().seq(); };
  truths.erase(std::unique(truths.begin(), truths.end(), sameSeq), truths.end());
  cmds.erase(std::unique(cmds.begin(), cmds.end(), sameSeq), cmds.end());
  std::map<int64_t, const PlantTruth*> truth_of_tick;
  for (const auto& t : truths) truth_of_tick.emplace(t.header().tick(), &t);
  scv::hil::RunMetrics metrics(s.reference, s.control_period_s, scv::hil::controllerContext(s).model.u_trim);
  for (const auto& a : actuators)
    metrics.addActuator(
        static_cast<long>(a.header().tick()) / s.sensor_decimation,
        a.travel_saturated()[0] || a.travel_saturated()[1] || a.rate_saturated()[0] || a.rate_saturated()[1]);
  scv::hil::ReferenceGenerator ref(s.reference);
  size_t ti = 0;
  for (const auto& c : cmds) {
    if (!c.computed()) continue;
    const PlantTruth* tr = nullptr;
    if (mode == Mode::kLockstep) {
      if (auto it = truth_of_tick.find(c.header().tick()); it != truth_of_tick.end()) tr = it->second;
    } else {  // the newest truth published at or before the command's bench time
      while (ti + 1 < truths.size() && truths[ti + 1].header().t_s() <= c.header().t_s()) ++ti;
      if (ti < truths.size() && truths[ti].header().t_s() <= c.header().t_s()) tr = &truths[ti];
    }
    if (!tr) continue;
    scv::hil::MetricsSample m;
    m.t = c.header().t_s();
    m.truth = scv::hil::Vec4(tr->z_m(), tr->w_mps(), tr->theta_rad(), tr->q_radps());
    m.reference = ref.at(m.t);
    m.planing_force_N = tr->planing_force_N();
    m.contact = tr->contact() != static_cast<int>(Contact::kNone);
    m.status = static_cast<scv::control::ControllerStatus>(c.status());
    m.solve_time_ms = c.solve_time_ms();
    m.deadline_miss = c.deadline_missed();
    m.command = scv::hil::Vec2(c.delta_f_rad(), c.delta_c_rad());
    metrics.add(m);
  }
  return metrics.summary();
}

// Events from different services arrive in any order; they are replayed in bench-time order, and
// at equal times injections before detections before removals (a fault detected at the tick it
// was injected or cleared is attributed to it).
scv::faults::FaultLedger faultLedgerOf(std::vector<BenchEvent> events) {
  auto rank = [](const BenchEvent& e) {
    const std::string k = e.kind().to_string();
    return k == "fault_injected" ? 0 : k == "fault_detected" ? 1 : 2;
  };
  std::stable_sort(events.begin(), events.end(), [&](const BenchEvent& a, const BenchEvent& b) {
    if (a.header().t_s() != b.header().t_s()) return a.header().t_s() < b.header().t_s();
    return rank(a) < rank(b);
  });
  scv::faults::FaultLedger ledger;
  for (const auto& e : events) {
    try {
      ledger.onBenchEvent(e.kind().to_string(), e.text().to_string(), e.header().t_s());
    } catch (const std::exception&) {
      // a malformed fault event text (not written by scv_faults) is left out of the ledger
    }
  }
  return ledger;
}

// The actuator gateway's CAN counters (DIR/can_stats.json, written when it stops: counters and the
// bus state), or null when the run had no CAN link or the file cannot be read.
scv::common::Json canStatsOf(const std::filesystem::path& run_dir) {
  const std::filesystem::path p = run_dir / "can_stats.json";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) return {};
  try {
    // counters, and the bus state as a string
    const YAML::Node n = YAML::LoadFile(p.string());
    if (!n.IsMap()) return {};
    return scv::hil::yamlToJson(n);
  } catch (const YAML::Exception&) {
    return {};
  }
}

scv::hil::RunVerdict writeSummary(const std::filesystem::path& path, const RunFacts& f, const Recording& rec) {
  using scv::common::Json;
  const scv::hil::Scenario& scenario = f.in.scenario;
  const double dt = scenario.tickPeriod();
  const RunResult& r = f.result;
  const scv::hil::RunSummary metrics = computeSummary(scenario, f.in.mode, rec.truths, rec.commands, rec.actuators);
  Json j = scv::hil::summaryToJson(metrics);
  long misses = 0;
  Json by_service = Json::object();
  for (const char* s : scv::hil::kServiceNames) {
    auto it = rec.final_status.find(s);
    long m = it == rec.final_status.end() ? 0 : static_cast<long>(it->second.deadline_misses());
    by_service.set(s, m);
    misses += m;
  }
  // Every service's periods whose work ended past their deadline (real time; 0 in lockstep).
  j.set("deadline_misses", misses);
  j.set("deadline_misses_by_service", by_service);
  const scv::faults::FaultLedger ledger = faultLedgerOf(rec.events);
  scv::hil::RunOutcome outcome;
  outcome.completed = r.exit_code == 0;
  outcome.failure = r.error;
  outcome.deadline_misses = misses;
  outcome.max_deadline_misses = f.in.bench.max_deadline_misses;
  outcome.control_steps = metrics.control_steps;
  outcome.ticks_done = static_cast<long>(r.ticks_done);
  outcome.sensor_decimation = scenario.sensor_decimation;
  outcome.unattributed = ledger.unattributed();
  const scv::hil::RunVerdict verdict = scv::hil::judgeRun(outcome);
  j.set("completed", r.exit_code == 0);
  j.set("failure", verdict.failure.empty() ? Json() : Json(verdict.failure));
  scv::hil::setVerdict(j, verdict);
  j.set("scenario", scenario.name);
  j.set("mode", toString(f.in.mode));
  j.set("realtime_priority", f.realtime_scheduled ? f.in.bench.realtime_priority : 0);  // SCHED_FIFO priority, 0: off
  j.set("domain", f.domain);
  j.set("ticks", static_cast<long>(scenario.ticks()));
  j.set("ticks_done", r.ticks_done);
  j.set("wall_time_s", r.wall_s);
  j.set("loop_wall_time_s", r.loop_wall_s);
  // speed of the clocked part of the run (start-up and shutdown excluded)
  j.set("simulated_s_per_wall_s", r.loop_wall_s > 0 ? tickTime(r.ticks_done, dt) / r.loop_wall_s : 0.0);
  Json rec_rows = Json::object();
  for (const auto& [file, n] : rec.rows) rec_rows.set(file, static_cast<unsigned long long>(n));
  j.set("recorded_rows", rec_rows);
  j.set("faults", ledger.toJson());
  j.set("unattributed_detections", ledger.unattributedJson());
  j.set("can", canStatsOf(path.parent_path()));  // the gateway's CAN link counters (null without CAN)
  j.set("config", scv::hil::yamlToJson(scenario.resolved));
  scv::common::writeJsonFile(path.string(), j);
  return verdict;
}

}  // namespace scv::supervisor
