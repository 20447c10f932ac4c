#include "scv/faults/fault_schedule.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <sstream>

#include "scv/common/config.hpp"

namespace scv::faults {
namespace {

std::string exact(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::optional<double> parseNumber(const std::string& s) {
  if (s.empty()) return std::nullopt;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (errno != 0 || end != s.c_str() + s.size()) return std::nullopt;
  return v;
}

std::string underscored(std::string s) {
  std::replace(s.begin(), s.end(), ' ', '_');
  return s;
}

}  // namespace

std::vector<std::pair<std::string, std::string>> paramsToKeyValues(const std::map<std::string, double>& params) {
  std::vector<std::pair<std::string, std::string>> kv;
  for (const auto& [k, v] : params) kv.emplace_back(k, exact(v));
  return kv;
}

std::map<std::string, double> paramsFromKeyValues(const std::vector<std::pair<std::string, std::string>>& kv) {
  std::map<std::string, double> p;
  for (const auto& [k, v] : kv) {
    auto d = parseNumber(v);
    if (!d) throw FaultError("params." + k, "parameter " + k + " must be a number, got '" + v + "'");
    p[k] = *d;
  }
  return p;
}

// ---------------------------------------------------------------- events
std::string FaultEvent::benchText() const {
  std::ostringstream os;
  os << "id=" << spec.id << " kind=" << spec.kind << " target=" << spec.target << " origin=" << origin
     << " start=" << exact(spec.start_s);
  if (spec.duration_s) os << " duration=" << exact(*spec.duration_s);
  if (!spec.params.empty()) {
    os << " params=";
    bool first = true;
    for (const auto& [k, v] : spec.params) {
      os << (first ? "" : ",") << k << ":" << exact(v);
      first = false;
    }
  }
  if (type == Type::kCleared && !reason.empty()) os << " reason=" << underscored(reason);
  return os.str();
}

std::optional<FaultEvent> FaultEvent::fromBenchEvent(const std::string& bench_kind, const std::string& text,
                                                     double t_s) {
  FaultEvent e;
  if (bench_kind == "fault_injected") {
    e.type = Type::kInjected;
  } else if (bench_kind == "fault_cleared") {
    e.type = Type::kCleared;
  } else {
    return std::nullopt;
  }
  e.t_s = t_s;
  std::istringstream is(text);
  std::string tok;
  std::set<std::string> seen;
  while (is >> tok) {
    const auto eq = tok.find('=');
    if (eq == std::string::npos)
      throw FaultError("event", "malformed fault event token '" + tok + "' in '" + text + "'");
    const std::string key = tok.substr(0, eq), val = tok.substr(eq + 1);
    seen.insert(key);
    if (key == "id") {
      e.spec.id = val;
    } else if (key == "kind") {
      e.spec.kind = val;
    } else if (key == "target") {
      e.spec.target = val;
    } else if (key == "origin") {
      e.origin = val;
    } else if (key == "reason") {
      e.reason = val;
      std::replace(e.reason.begin(), e.reason.end(), '_', ' ');
    } else if (key == "start" || key == "duration") {
      auto d = parseNumber(val);
      if (!d) throw FaultError("event", "malformed " + key + " '" + val + "' in fault event '" + text + "'");
      if (key == "start")
        e.spec.start_s = *d;
      else
        e.spec.duration_s = *d;
    } else if (key == "params") {
      std::istringstream ps(val);
      std::string item;
      while (std::getline(ps, item, ',')) {
        const auto c = item.find(':');
        auto d = c == std::string::npos ? std::nullopt : parseNumber(item.substr(c + 1));
        if (!d) throw FaultError("event", "malformed parameter '" + item + "' in fault event '" + text + "'");
        e.spec.params[item.substr(0, c)] = *d;
      }
    } else {
      throw FaultError("event", "unknown key '" + key + "' in fault event '" + text + "'");
    }
  }
  for (const char* required : {"id", "kind", "target"})
    if (!seen.count(required))
      throw FaultError("event", std::string("fault event without ") + required + ": '" + text + "'");
  return e;
}

// ---------------------------------------------------------------- schedule
FaultSchedule::FaultSchedule(const std::vector<FaultSpec>& faults, Filter accepts) : accepts_(std::move(accepts)) {
  std::set<std::string> ids;
  for (const auto& f : faults) {
    FaultSpec n = normalizeFault(f);
    if (!ids.insert(n.id).second) throw FaultError("id", "duplicate fault id '" + n.id + "'");
    if (this->accepts(n)) add(std::move(n), "scenario");
  }
}

void FaultSchedule::add(FaultSpec normalized, std::string origin) {
  ScheduledFault f;
  f.spec = std::move(normalized);
  f.origin = std::move(origin);
  if (f.spec.duration_s) {
    f.end_s = f.spec.start_s + *f.spec.duration_s;
    f.end_reason = "duration elapsed";
  }
  faults_.push_back(std::move(f));
}

bool FaultSchedule::contains(const std::string& id) const {
  return std::any_of(faults_.begin(), faults_.end(), [&](const ScheduledFault& f) { return f.spec.id == id; });
}

bool FaultSchedule::inject(FaultSpec spec, double t_now) {
  spec.start_s = std::max(spec.start_s, t_now);
  FaultSpec n = normalizeFault(std::move(spec));
  if (!accepts(n)) return false;
  if (contains(n.id)) throw FaultError("id", "fault id '" + n.id + "' is already in use");
  add(std::move(n), "live");
  return true;
}

int FaultSchedule::clear(const std::string& id, double t_now) {
  int n = 0;
  for (auto it = faults_.begin(); it != faults_.end();) {
    if (!id.empty() && it->spec.id != id) {
      ++it;
      continue;
    }
    if (it->spec.start_s > t_now + ScheduledFault::kTimeEps) {  // not started: it never happens
      it = faults_.erase(it);
      ++n;
      continue;
    }
    if (t_now < it->end_s) {
      it->end_s = t_now;
      it->end_reason = "cleared by command";
      ++n;
    }
    ++it;
  }
  return n;
}

CommandResult FaultSchedule::handle(const FaultCommand& cmd, double t_now) {
  CommandResult r;
  try {
    if (cmd.action == FaultCommand::Action::kClear) {
      r.status = clear(cmd.spec.id, t_now) > 0 ? CommandResult::Status::kAccepted : CommandResult::Status::kNotMine;
    } else {
      r.status = inject(cmd.spec, t_now) ? CommandResult::Status::kAccepted : CommandResult::Status::kNotMine;
    }
  } catch (const FaultError& e) {
    r.status = CommandResult::Status::kRejected;
    r.message = e.what();
  }
  return r;
}

std::vector<FaultEvent> FaultSchedule::advance(double t) {
  struct Pending {
    double change_s;
    int order;  // injected before cleared for the same fault
    std::size_t index;
  };
  std::vector<Pending> p;
  for (std::size_t i = 0; i < faults_.size(); ++i) {
    const auto& f = faults_[i];
    if (!f.injected_reported && f.spec.start_s <= t + ScheduledFault::kTimeEps) p.push_back({f.spec.start_s, 0, i});
    if (!f.cleared_reported && f.end_s <= t + ScheduledFault::kTimeEps) p.push_back({f.end_s, 1, i});
  }
  std::sort(p.begin(), p.end(), [&](const Pending& a, const Pending& b) {
    if (a.change_s != b.change_s) return a.change_s < b.change_s;
    if (faults_[a.index].spec.id != faults_[b.index].spec.id)
      return faults_[a.index].spec.id < faults_[b.index].spec.id;
    return a.order < b.order;
  });
  std::vector<FaultEvent> events;
  for (const auto& x : p) {
    auto& f = faults_[x.index];
    FaultEvent e;
    e.type = x.order == 0 ? FaultEvent::Type::kInjected : FaultEvent::Type::kCleared;
    e.t_s = t;
    e.spec = f.spec;
    e.origin = f.origin;
    if (x.order == 0) {
      f.injected_reported = true;
    } else {
      f.cleared_reported = true;
      e.reason = f.end_reason;
    }
    events.push_back(std::move(e));
  }
  return events;
}

std::vector<const ScheduledFault*> FaultSchedule::activeAt(double t) const {
  std::vector<const ScheduledFault*> a;
  for (const auto& f : faults_)
    if (f.activeAt(t)) a.push_back(&f);
  std::stable_sort(a.begin(), a.end(),
                   [](const ScheduledFault* x, const ScheduledFault* y) { return x->spec.start_s < y->spec.start_s; });
  return a;
}

std::vector<const ScheduledFault*> FaultSchedule::activeAt(double t, const std::string& kind,
                                                           const std::string& target) const {
  std::vector<const ScheduledFault*> a;
  for (const auto* f : activeAt(t))
    if (f->spec.kind == kind && f->spec.target == target) a.push_back(f);
  return a;
}

FaultSchedule::Filter ownedBy(FaultOwner owner) {
  return [owner](const FaultSpec& s) { return ownerOf(s) == owner; };
}
FaultSchedule::Filter ofClass(FaultClass c) {
  return [c](const FaultSpec& s) { return classOf(s) == c; };
}
FaultSchedule::Filter commOnTopic(const std::string& topic) {
  return [topic](const FaultSpec& s) { return classOf(s) == FaultClass::kComm && s.target == topic; };
}

// ---------------------------------------------------------------- YAML
std::vector<FaultSpec> parseFaults(const YAML::Node& faults, const std::string& file, const std::string& key) {
  using scv::common::ConfigError;
  std::vector<FaultSpec> out;
  if (!faults || faults.IsNull()) return out;
  if (!faults.IsSequence())
    throw ConfigError(file, key, scv::common::lineOf(faults),
                      "must be a list of faults (- kind: ..., target: ..., start_s: ...)");
  std::set<std::string> ids;
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const YAML::Node item = faults[i];
    const std::string prefix = key + "[" + std::to_string(i) + "]";
    if (!item.IsMap())
      throw ConfigError(file, prefix, scv::common::lineOf(item), "each fault must be a map with kind, target, start_s");
    scv::common::ConfigReader r(item, file, prefix);
    FaultSpec s;
    s.id = r.string("id", "f" + std::to_string(i + 1));
    s.kind = r.string("kind");
    s.target = r.string("target");
    s.start_s = r.nonNegative("start_s", 0.0);
    if (r.has("duration_s")) s.duration_s = r.positive("duration_s");
    std::map<std::string, int> param_lines;
    if (r.has("params")) {
      r.skip("params");
      const YAML::Node p = item["params"];
      if (!p.IsMap()) r.fail("params", "must be a map of parameter name to number, e.g. {offset: 0.1}");
      for (const auto& kv : p) {
        const std::string name = kv.first.as<std::string>();
        const std::string pkey = prefix + ".params." + name;
        const int line = scv::common::lineOf(kv.second);
        std::optional<double> v;
        if (kv.second.IsScalar()) v = parseNumber(kv.second.Scalar());
        if (!v || !std::isfinite(*v)) throw ConfigError(file, pkey, line, "must be a finite number");
        s.params[name] = *v;
        param_lines[name] = line;
      }
    }
    r.rejectUnknown();
    if (!ids.insert(s.id).second) r.fail("id", "duplicate fault id '" + s.id + "'");
    try {
      out.push_back(normalizeFault(s));
    } catch (const FaultError& e) {
      const std::string& field = e.field;
      if (field.rfind("params.", 0) == 0) {
        const std::string name = field.substr(7);
        throw ConfigError(file, prefix + "." + field, param_lines.count(name) ? param_lines[name] : r.lineOf("params"),
                          e.what());
      }
      r.fail(field, e.what());
    }
  }
  return out;
}

std::vector<FaultSpec> loadScenarioFaults(const std::string& path) {
  const YAML::Node root = scv::common::loadYamlFile(path);
  return parseFaults(root["faults"], path);
}

}  // namespace scv::faults
