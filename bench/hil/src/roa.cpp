#include "scv/hil/roa.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "scv/common/config.hpp"
#include "scv/control/controller.hpp"
#include "scv/hil/inprocess_loop.hpp"

namespace scv::hil {

using scv::common::Json;

RoaSearch findLargestPassing(const std::function<void(RoaProbe&)>& probe, double max_amplitude_m, double resolution_m,
                             int scan_points) {
  if (!(max_amplitude_m > 0.0) || !std::isfinite(max_amplitude_m))
    throw std::invalid_argument("the maximum amplitude must be finite and > 0");
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m))
    throw std::invalid_argument("the resolution must be finite and > 0");
  if (scan_points < 1) throw std::invalid_argument("the scan needs at least one point");
  RoaSearch s;
  auto run = [&](double a, const char* phase) {
    RoaProbe p;
    p.amplitude_m = a;
    p.phase = phase;
    probe(p);
    s.probes.push_back(p);
    return p.pass;
  };
  double lo = 0.0;
  std::optional<double> hi;
  for (int i = 1; i <= scan_points; ++i) {
    const double a = max_amplitude_m * static_cast<double>(i) / static_cast<double>(scan_points);
    if (run(a, "scan")) {
      lo = a;
    } else {
      hi = a;
      s.first_scan_failure_m = a;
      break;
    }
  }
  while (hi && *hi - lo > resolution_m) {
    const double mid = 0.5 * (lo + *hi);
    if (run(mid, "bisect"))
      lo = mid;
    else
      hi = mid;
  }
  s.largest_pass_m = lo;
  s.smallest_fail_m = hi;
  return s;
}

double defaultSettleLimit(const Scenario& s) { return 0.8 * s.duration_s; }

bool settleCriterion(const RunSummary& s, double settle_limit_s, std::string* reason) {
  auto fail = [&](const std::string& why) {
    if (reason) *reason = why;
    return false;
  };
  const auto inv = s.status_counts.find("invalid_input");
  if (inv != s.status_counts.end() && inv->second > 0)
    return fail(std::to_string(inv->second) + " invalid_input steps");
  bool finite = std::isfinite(s.peak_planing_force_N) && s.rms_depth_error_m && std::isfinite(*s.rms_depth_error_m);
  if (s.max_abs_delta_rad)
    for (double v : *s.max_abs_delta_rad) finite = finite && std::isfinite(v);
  if (!finite) return fail("non-finite metrics");
  if (!s.settling_time_s) return fail("not settled (outside the 2 % band at the end)");
  if (*s.settling_time_s > settle_limit_s) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "settled late (%.3f s > %.3f s)", *s.settling_time_s, settle_limit_s);
    return fail(buf);
  }
  if (reason) reason->clear();
  return true;
}

namespace {
std::string number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}
}  // namespace

RoaResult runRoa(const std::string& scenario_path, const RoaOptions& options,
                 const std::function<void(const std::string&, const std::string&, const RoaProbe&)>& on_probe) {
  RoaResult r;
  r.options = options;
  const Scenario base = loadScenario(scenario_path, options.sets);
  if (base.reference.type != "step") {
    int line = 0;  // 0: set by --set
    try {
      const YAML::Node doc = YAML::LoadFile(scenario_path);
      if (doc["reference"] && doc["reference"]["type"]) line = doc["reference"]["type"].Mark().line + 1;
    } catch (const std::exception&) {
    }
    bool from_set = false;
    for (const auto& kv : options.sets) from_set = from_set || kv.rfind("reference.type=", 0) == 0;
    if (from_set) line = 0;
    throw scv::common::ConfigError(
        base.file, "reference.type", line,
        "scvbench roa searches step amplitudes: the reference must be a step, got '" + base.reference.type + "'");
  }
  r.scenario = base.name;
  r.settle_limit_s = options.settle_limit_s.value_or(defaultSettleLimit(base));
  if (options.controllers.empty()) throw std::invalid_argument("no controller to search");
  const auto names = scv::control::controllerNames();
  for (const auto& c : options.controllers)
    if (std::find(names.begin(), names.end(), c) == names.end()) {
      std::string valid;
      for (const auto& n : names) valid += (valid.empty() ? "" : ", ") + n;
      throw std::invalid_argument("unknown controller '" + c + "' (valid: " + valid + ")");
    }
  // Every controller's scenario is loaded (and so checked) before the first run.
  for (const auto& c : options.controllers) {
    std::vector<std::string> sets = options.sets;
    sets.push_back("mpc.controller=" + c);
    (void)loadScenario(scenario_path, sets);
  }
  for (const auto& c : options.controllers) {
    RoaResult::PerController pc;
    pc.controller = c;
    for (const char* dir : {"down", "up"}) {
      const double sign = std::string(dir) == "down" ? 1.0 : -1.0;
      auto probe = [&](RoaProbe& p) {
        std::vector<std::string> sets = options.sets;
        sets.push_back("mpc.controller=" + c);
        sets.push_back("reference.amplitude_m=" + number(sign * p.amplitude_m));
        try {
          InProcessLoop loop(loadScenario(scenario_path, sets));
          loop.run();
          const RunSummary s = loop.summary();
          p.settling_time_s = s.settling_time_s;
          p.pass = settleCriterion(s, r.settle_limit_s, &p.reason);
        } catch (const scv::common::ConfigError&) {
          throw;  // bad input is not a probe's failure
        } catch (const std::exception& e) {
          p.pass = false;
          p.reason = std::string("run failed: ") + e.what();
        }
        if (on_probe) on_probe(c, dir, p);
      };
      RoaSearch s = findLargestPassing(probe, options.max_amplitude_m, options.resolution_m, options.scan_points);
      (std::string(dir) == "down" ? pc.down : pc.up) = std::move(s);
    }
    r.controllers.push_back(std::move(pc));
  }
  return r;
}

namespace {
Json opt(const std::optional<double>& v) { return v ? Json(*v) : Json(); }
Json searchJson(const RoaSearch& s) {
  Json j = Json::object();
  j.set("amplitude_m", s.largest_pass_m);
  j.set("smallest_failure_m", opt(s.smallest_fail_m));
  j.set("first_scan_failure_m", opt(s.first_scan_failure_m));
  Json runs = Json::array();
  for (const auto& p : s.probes) {
    Json q = Json::object();
    q.set("amplitude_m", p.amplitude_m);
    q.set("phase", p.phase);
    q.set("settled", p.pass);
    q.set("settling_time_s", opt(p.settling_time_s));
    q.set("reason", p.reason.empty() ? Json() : Json(p.reason));
    runs.push(q);
  }
  j.set("runs", runs);
  return j;
}
std::string fmt(double v, const char* f = "%.3f") {
  char buf[48];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}
std::string fmt(const std::optional<double>& v) { return v ? fmt(*v) : std::string("none"); }
}  // namespace

Json roaToJson(const RoaResult& r) {
  Json j = Json::object();
  j.set("scenario", r.scenario);
  Json crit = Json::object();
  crit.set("settle_limit_s", r.settle_limit_s);
  crit.set("text",
           "settles: the in-process run completes, settling_time_s (2 % band) is not null and <= "
           "settle_limit_s, no invalid_input step, finite metrics");
  crit.set("monotonicity_assumed", true);
  j.set("criterion", crit);
  Json search = Json::object();
  search.set("max_amplitude_m", r.options.max_amplitude_m);
  search.set("resolution_m", r.options.resolution_m);
  search.set("scan_points", r.options.scan_points);
  Json sets = Json::array();
  for (const auto& s : r.options.sets) sets.push(s);
  search.set("sets", sets);
  j.set("search", search);
  Json cs = Json::object();
  for (const auto& c : r.controllers) {
    Json e = Json::object();
    e.set("down", searchJson(c.down));
    e.set("up", searchJson(c.up));
    cs.set(c.controller, e);
  }
  j.set("controllers", cs);
  return j;
}

std::string roaMarkdown(const RoaResult& r) {
  std::ostringstream os;
  os << "Largest depth step settled on " << r.scenario << " (settling time <= " << fmt(r.settle_limit_s)
     << " s, 2 % band; max " << fmt(r.options.max_amplitude_m) << " m, resolution " << fmt(r.options.resolution_m)
     << " m; down = deeper, +z)\n\n";
  os << "| controller | down, m | up, m | first scan failure down / up, m | runs |\n";
  os << "| --- | --- | --- | --- | --- |\n";
  for (const auto& c : r.controllers) {
    auto amp = [&](const RoaSearch& s) { return fmt(s.largest_pass_m) + (s.smallest_fail_m ? "" : " (max passed)"); };
    os << "| " << c.controller << " | " << amp(c.down) << " | " << amp(c.up) << " | "
       << fmt(c.down.first_scan_failure_m) << " / " << fmt(c.up.first_scan_failure_m) << " | "
       << c.down.probes.size() + c.up.probes.size() << " |\n";
  }
  return os.str();
}

}  // namespace scv::hil
