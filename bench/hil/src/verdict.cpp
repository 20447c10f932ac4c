#include "scv/hil/verdict.hpp"

#include <sstream>

namespace scv::hil {

RunVerdict judgeRun(const RunOutcome& o) {
  RunVerdict v;
  if (o.deadline_misses > 0) v.reasons.push_back(std::to_string(o.deadline_misses) + " deadline misses");
  const long expected_steps = (o.ticks_done + o.sensor_decimation - 1) / o.sensor_decimation;
  if (o.control_steps < expected_steps)
    v.reasons.push_back("only " + std::to_string(o.control_steps) + " of " + std::to_string(expected_steps) +
                        " control steps computed");
  if (!o.unattributed.empty()) {
    const scv::faults::Detection& d = o.unattributed.front();
    std::ostringstream os;
    os << o.unattributed.size()
       << " detection(s) no injected fault explains (first: " << scv::faults::toString(d.signal)
       << (d.subject.empty() ? "" : " on " + d.subject) << " at " << d.t_s << " s)";
    v.reasons.push_back(os.str());
  }
  if (!o.completed) {
    v.verdict = "failed";
    v.failure = o.failure;
  } else if (o.max_deadline_misses && o.deadline_misses > *o.max_deadline_misses) {
    v.verdict = "failed";
    v.failure = std::to_string(o.deadline_misses) +
                " deadline misses exceed bench.max_deadline_misses = " + std::to_string(*o.max_deadline_misses);
  } else {
    v.verdict = v.reasons.empty() ? "ok" : "degraded";
  }
  return v;
}

void setVerdict(scv::common::Json& summary, const RunVerdict& v) {
  summary.set("verdict", v.verdict);
  scv::common::Json reasons = scv::common::Json::array();
  for (const auto& why : v.reasons) reasons.push(why);
  summary.set("degraded_reasons", reasons);
}

}  // namespace scv::hil
