#include "scv/hil/verdict.hpp"

#include <algorithm>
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
    // Every kind of detection by name (signal and subject, in the order first seen): what stalled
    // or went wrong is then readable from the reason itself, e.g. a stopped mpc's command_timeout,
    // deadline_missed and liveliness_lost.
    struct Kind {
      std::string name;
      double first_t;
      long count;
    };
    std::vector<Kind> kinds;
    for (const scv::faults::Detection& d : o.unattributed) {
      const std::string name =
          std::string(scv::faults::toString(d.signal)) + (d.subject.empty() ? "" : " on " + d.subject);
      auto it = std::find_if(kinds.begin(), kinds.end(), [&](const Kind& k) { return k.name == name; });
      if (it == kinds.end())
        kinds.push_back({name, d.t_s, 1});
      else
        ++it->count;
    }
    constexpr size_t kNamed = 8;
    std::ostringstream os;
    os << o.unattributed.size() << " detection(s) no injected fault explains: ";
    for (size_t i = 0; i < kinds.size() && i < kNamed; ++i) {
      os << (i ? ", " : "") << kinds[i].name << " at " << kinds[i].first_t << " s";
      if (kinds[i].count > 1) os << " (and " << kinds[i].count - 1 << " more)";
    }
    if (kinds.size() > kNamed) os << ", and " << kinds.size() - kNamed << " other kind(s)";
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
