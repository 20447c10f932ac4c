#pragma once
// summary.json of a run (also of a failed one: what was recorded up to the failure): the metrics
// of the recorded truths and commands (as scv::hil::InProcessLoop computes them), deadline misses
// per service, the outcome, the speed of the clocked part, the rows recorded, the fault ledger and
// the resolved scenario.
#include <filesystem>
#include <vector>

#include "scv/common/json.hpp"
#include "scv/faults/ledger.hpp"
#include "scv/hil/metrics.hpp"
#include "scv/hil/verdict.hpp"
#include "scv/supervisor/recorder.hpp"
#include "scv/supervisor/run_bench.hpp"
#include "scv/supervisor/startup.hpp"

namespace scv::supervisor {

// Pairs each computed command with the plant truth it was computed for (lockstep: of its tick;
// real time: the newest published at or before it) and feeds the metrics exactly as
// scv::hil::InProcessLoop does (truth(k), reference(t_k), command(k)); the command rate starts from
// the trim the actuator starts at. The actuator states' saturation flags count the control steps
// (header tick / sensor_decimation) in which the actuator clipped (actuator_clipped_steps).
scv::hil::RunSummary computeSummary(const scv::hil::Scenario& s, scv::dds::Mode mode,
                                    std::vector<scv::dds::PlantTruth> truths,
                                    std::vector<scv::dds::ControlCommand> cmds,
                                    const std::vector<scv::dds::ActuatorState>& actuators = {});

// Every fault and detection bench event into one FaultLedger (summary.json "faults" and
// "unattributed_detections").
scv::faults::FaultLedger faultLedgerOf(std::vector<scv::dds::BenchEvent> events);

// What the summary says beyond the recording.
struct RunFacts {
  const RunInput& in;
  int domain;
  bool realtime_scheduled;  // SCHED_FIFO was on
  const RunResult& result;  // exit code, error, ticks done, wall times
};
// Writes summary.json and returns the run's verdict (scv/hil/verdict.hpp): a "failed" verdict of a
// run that exited 0 (its deadline-miss budget exceeded) is the caller's to turn into exit 1.
// Throws on a failure to compute or write it.
scv::hil::RunVerdict writeSummary(const std::filesystem::path& path, const RunFacts& facts, const Recording& rec);

}  // namespace scv::supervisor
