#pragma once
// A run's verdict for summary.json (`verdict`, `degraded_reasons`), the same rule for `scvbench run`
// and `scvbench closed-loop`:
//   failed    the run did not complete, or its deadline misses exceed the scenario's budget
//             (bench.max_deadline_misses): then the run exits 1 and `failure` says why;
//   degraded  it completed, but not as a clean run of the scenario: deadline misses (real time),
//             control steps fewer than the scenario's, or detections that no injected fault
//             explains (a stalled service, an anomaly the bench did not inject); each is a reason;
//   ok        none of these.
#include <optional>
#include <string>
#include <vector>

#include "scv/common/json.hpp"
#include "scv/faults/ledger.hpp"

namespace scv::hil {

struct RunOutcome {
  bool completed = false;
  std::string failure;  // why it did not complete (empty if it did)
  long deadline_misses = 0;
  std::optional<long> max_deadline_misses;  // bench.max_deadline_misses; nullopt: no budget
  long control_steps = 0;
  long ticks_done = 0;  // the scenario's control steps of these are expected
  int sensor_decimation = 1;
  std::vector<scv::faults::Detection> unattributed;
};

struct RunVerdict {
  std::string verdict;  // "ok", "degraded", "failed"
  std::vector<std::string> reasons;
  std::string failure;  // set when failed: the outcome's failure or the exceeded budget
};

RunVerdict judgeRun(const RunOutcome& o);
// summary.json's "verdict" and "degraded_reasons" (its "failure" stays the caller's).
void setVerdict(scv::common::Json& summary, const RunVerdict& v);

}  // namespace scv::hil
