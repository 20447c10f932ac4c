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
  std::string error;          // why the run stopped early (empty when completed), e.g. a recording's write error
  std::string summary_error;  // why summary.json could not be written (empty when it was)
  long ticks_done = 0;
  std::string verdict;  // summary.json's: ok / degraded / failed (judgeRun)
  RunSummary summary;
};

// Bad configuration -> scv::common::ConfigError / std::invalid_argument before anything is
// written; a failure during the run (e.g. a diverging plant) -> completed = false, with what was
// recorded up to then on disk; a recording that cannot be written fails the run the same way
// (error names the file). std::runtime_error if DIR's files cannot be created.
ClosedLoopResult runClosedLoop(const Scenario& scenario, const std::string& out_dir);

}  // namespace scv::hil
