#include "scv/faults/ledger.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <set>
#include <sstream>

namespace scv::faults {
namespace {

// Topics (and, for the sensor path, channels) whose traffic stops when `service` stops.
std::set<std::string> downstreamOf(const std::string& service) {
  std::set<std::string> s{service};
  auto addChannels = [&] {
    for (const auto& c : sensorChannels()) s.insert(c);
  };
  if (service == "plant") {
    s.insert({"truth", "sensor", "command"});
    addChannels();
  } else if (service == "sensor-emulator") {
    s.insert({"sensor", "command"});
    addChannels();
  } else if (service == "mpc") {
    s.insert("command");
  } else if (service == "actuator-gateway") {
    s.insert({"actuator", "can", "fin", "cavitator"});
  }
  return s;
}

std::set<std::string> relatedSubjects(const FaultSpec& f) {
  switch (classOf(f)) {
    case FaultClass::kSensor:
    case FaultClass::kActuator:
      return {f.target};
    case FaultClass::kComm: {
      std::set<std::string> s{f.target};
      if (f.target == "truth" || f.target == "sensor")
        for (const auto& c : sensorChannels()) s.insert(c);
      if (f.target == "truth") s.insert("sensor");
      return s;
    }
    case FaultClass::kPlant:
      return {};  // any subject
    case FaultClass::kProcess:
      return downstreamOf(f.target);
    case FaultClass::kCompute:
      return {"mpc", "command"};
  }
  return {};
}

}  // namespace

std::string Detection::benchText() const {
  return std::string("signal=") + toString(signal) + " subject=" + subject + " | " + reaction;
}

std::optional<Detection> Detection::fromBenchEvent(const std::string& bench_kind, const std::string& text, double t_s) {
  if (bench_kind != kBenchKind) return std::nullopt;
  const auto bar = text.find(" | ");
  if (bar == std::string::npos) throw FaultError("event", "malformed detection event '" + text + "'");
  Detection d;
  d.t_s = t_s;
  d.reaction = text.substr(bar + 3);
  std::istringstream is(text.substr(0, bar));
  std::string tok;
  bool have_signal = false;
  while (is >> tok) {
    if (tok.rfind("signal=", 0) == 0) {
      auto s = detectionSignalFromString(tok.substr(7));
      if (!s) throw FaultError("event", "unknown detection signal in '" + text + "'");
      d.signal = *s;
      have_signal = true;
    } else if (tok.rfind("subject=", 0) == 0) {
      d.subject = tok.substr(8);
    } else {
      throw FaultError("event", "malformed detection event '" + text + "'");
    }
  }
  if (!have_signal) throw FaultError("event", "detection event without signal: '" + text + "'");
  return d;
}

bool explains(const FaultSpec& f, const Detection& d) {
  const KindSpec* k = findKind(f.kind);
  if (!k || std::find(k->detected_by.begin(), k->detected_by.end(), d.signal) == k->detected_by.end()) return false;
  if (d.subject.empty()) return true;
  const auto rel = relatedSubjects(f);
  return rel.empty() || rel.count(d.subject) > 0;
}

void FaultLedger::onEvent(const FaultEvent& e) {
  auto it =
      std::find_if(entries_.begin(), entries_.end(), [&](const LedgerEntry& x) { return x.spec.id == e.spec.id; });
  if (e.type == FaultEvent::Type::kInjected) {
    if (it != entries_.end()) return;  // the same event seen twice (e.g. a re-delivered bench event)
    LedgerEntry le;
    le.spec = e.spec;
    le.origin = e.origin;
    le.injected_at_s = e.t_s;
    entries_.push_back(std::move(le));
  } else if (it != entries_.end() && !it->cleared_at_s) {
    it->cleared_at_s = e.t_s;
  }
}

std::vector<std::string> FaultLedger::onDetection(const Detection& d) {
  // Faults active at the detection's time that can explain it; only when there is none, faults
  // cleared within the grace window (their after-effects).
  std::vector<LedgerEntry*> active, recent;
  for (auto& e : entries_) {
    if (e.injected_at_s > d.t_s || !explains(e.spec, d)) continue;
    if (!e.cleared_at_s || d.t_s < *e.cleared_at_s) {
      active.push_back(&e);
    } else if (d.t_s <= *e.cleared_at_s + grace_s_) {
      recent.push_back(&e);
    }
  }
  std::vector<std::string> ids;
  for (LedgerEntry* e : active.empty() ? recent : active) {
    if (!e->detected_at_s) e->detected_at_s = d.t_s;
    if (!d.reaction.empty() && std::find(e->reacted.begin(), e->reacted.end(), d.reaction) == e->reacted.end())
      e->reacted.push_back(d.reaction);
    ids.push_back(e->spec.id);
  }
  if (ids.empty()) unattributed_.push_back(d);
  return ids;
}

void FaultLedger::onBenchEvent(const std::string& kind, const std::string& text, double t_s) {
  if (auto e = FaultEvent::fromBenchEvent(kind, text, t_s)) {
    onEvent(*e);
  } else if (auto d = Detection::fromBenchEvent(kind, text, t_s)) {
    onDetection(*d);
  }
}

scv::common::Json FaultLedger::toJson() const {
  using scv::common::Json;
  Json arr = Json::array();
  auto opt = [](const std::optional<double>& v) { return v ? Json(*v) : Json(); };
  for (const auto& e : entries_) {
    Json o = Json::object();
    o.set("id", e.spec.id);
    o.set("kind", e.spec.kind);
    o.set("target", e.spec.target);
    o.set("origin", e.origin);
    Json p = Json::object();
    for (const auto& [k, v] : e.spec.params) p.set(k, v);
    o.set("params", p);
    o.set("injected_at_s", e.injected_at_s);
    o.set("cleared_at_s", opt(e.cleared_at_s));
    o.set("detected_at_s", opt(e.detected_at_s));
    o.set("detection_latency_s", e.detected_at_s ? Json(*e.detected_at_s - e.injected_at_s) : Json());
    Json r = Json::array();
    for (const auto& s : e.reacted) r.push(s);
    o.set("reacted", r);
    arr.push(o);
  }
  return arr;
}

scv::common::Json FaultLedger::unattributedJson() const {
  using scv::common::Json;
  Json arr = Json::array();
  for (const Detection& d : unattributed_) {
    Json o = Json::object();
    o.set("t_s", d.t_s);
    o.set("signal", toString(d.signal));
    o.set("subject", d.subject);
    o.set("reaction", d.reaction);
    arr.push(o);
  }
  return arr;
}

}  // namespace scv::faults
