#pragma once
// A recorded in-process run (`scvbench closed-loop`): InProcessLoop plus the recording layout of
// `scvbench run`, so that the two can be compared file by file. DIR gets
//   plant_truth.csv, sensor_sample.csv, control_command.csv, actuator_state.csv
//                            the lockstep recording's columns; seq = tick, source = the service
//                            that would have published the row; deterministic (byte-identical
//                            from run to run)
//   timing.csv               solve time of each control step (wall clock, not deterministic)
//   scenario.resolved.yaml   the resolved scenario
//   summary.json             the metrics (summaryToJson), completed, failure, scenario, mode
//                            ("inprocess"), controller, ticks, ticks_done, config
#include <string>

#include "scv/hil/metrics.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::hil {

struct ClosedLoopResult {
  bool completed = false;
  std::string error;  // why the run stopped early (empty when completed)
  long ticks_done = 0;
  RunSummary summary;
};

// Bad configuration -> scv::common::ConfigError / std::invalid_argument before anything is
// written; a failure during the run (e.g. a diverging plant) -> completed = false, with what was
// recorded up to then on disk. std::runtime_error if DIR cannot be written.
ClosedLoopResult runClosedLoop(const Scenario& scenario, const std::string& out_dir);

}  // namespace scv::hil
