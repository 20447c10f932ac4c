#include "scv/supervisor/live_bench.hpp"

#include <signal.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <ostream>
#include <stdexcept>

#include "scv/common/json.hpp"
#include "scv/dds/participant.hpp"
#include "scv/supervisor/bench_map.hpp"

namespace fs = std::filesystem;

namespace scv::supervisor {
using namespace scv::dds;

std::string liveStatePath() {
  if (const char* p = std::getenv("SCVBENCH_UP_STATE"); p && *p) return p;
  if (const char* x = std::getenv("XDG_RUNTIME_DIR"); x && *x)
    return (fs::path(x) / "scvbench-up" / "current.json").string();
  return "/tmp/scvbench-up-" + std::to_string(::getuid()) + "/current.json";
}

void writeLiveState(const LiveBenchState& s) {
  const fs::path p = liveStatePath();
  std::error_code ec;
  fs::create_directories(p.parent_path(), ec);
  scv::common::Json j = scv::common::Json::object();
  j.set("pid", static_cast<long>(s.pid));
  j.set("domain", s.domain);
  j.set("run_dir", s.run_dir);
  j.set("scenario", s.scenario);
  j.set("qos", s.qos);
  // written to a temporary file and renamed: a reader never sees half a file
  const fs::path tmp = p.string() + ".tmp";
  scv::common::writeJsonFile(tmp.string(), j);
  fs::rename(tmp, p, ec);
  if (ec) throw std::runtime_error("cannot write " + p.string() + ": " + ec.message());
}

LiveBenchState readLiveState() {
  const std::string p = liveStatePath();
  if (!fs::exists(p))
    throw std::runtime_error("no bench is up (no " + p + "; start one with 'scvbench up SCENARIO.yaml')");
  LiveBenchState s;
  try {
    const YAML::Node n = YAML::LoadFile(p);  // JSON is YAML
    s.pid = n["pid"].as<pid_t>();
    s.domain = n["domain"].as<int>();
    s.run_dir = n["run_dir"].as<std::string>();
    s.scenario = n["scenario"].as<std::string>();
    s.qos = n["qos"].as<std::string>();
  } catch (const std::exception& e) {
    throw std::runtime_error("no bench is up (" + p + " is unreadable: " + e.what() + ")");
  }
  if (s.pid <= 0 || (::kill(s.pid, 0) != 0 && errno == ESRCH))
    throw std::runtime_error("no bench is up (" + p + " names process " + std::to_string(s.pid) + ", which has ended)");
  return s;
}

void removeLiveState(pid_t owner) {
  try {
    const YAML::Node n = YAML::LoadFile(liveStatePath());
    if (n["pid"].as<pid_t>() != owner) return;
  } catch (const std::exception&) {
    return;
  }
  std::error_code ec;
  fs::remove(liveStatePath(), ec);
}

FaultCommand toIdl(const scv::faults::FaultCommand& cmd) {
  FaultCommand c;
  c.header().t_s(cmd.spec.start_s);
  c.header().tick(-1);  // not from the bench clock: the services stamp what they apply
  c.id(cmd.spec.id);
  c.action(static_cast<int32_t>(cmd.action));
  c.kind(cmd.spec.kind);
  c.target(cmd.spec.target);
  c.start_s(cmd.spec.start_s);
  c.duration_s(scv::faults::durationToIdl(cmd.spec.duration_s));
  for (const auto& [k, v] : scv::faults::paramsToKeyValues(cmd.spec.params)) {
    KeyValue kv;
    kv.key(k);
    kv.value(v);
    c.params().push_back(kv);
  }
  return c;
}

scv::faults::FaultCommand fromIdl(const FaultCommand& c) {
  scv::faults::FaultCommand cmd;
  cmd.action = c.action() == static_cast<int32_t>(FaultAction::kClear) ? scv::faults::FaultCommand::Action::kClear
                                                                       : scv::faults::FaultCommand::Action::kInject;
  cmd.spec.id = c.id().to_string();
  cmd.spec.kind = c.kind().to_string();
  cmd.spec.target = c.target().to_string();
  cmd.spec.start_s = c.start_s();
  cmd.spec.duration_s = scv::faults::durationFromIdl(c.duration_s());
  std::vector<std::pair<std::string, std::string>> kv;
  for (const auto& p : c.params()) kv.emplace_back(p.key().to_string(), p.value().to_string());
  cmd.spec.params = scv::faults::paramsFromKeyValues(kv);
  return cmd;
}

bool publishFaultCommand(const scv::faults::FaultCommand& cmd, const LiveBenchState& bench, std::ostream& err,
                         std::chrono::milliseconds match_timeout) {
  Participant p(bench.domain, "scvbench", bench.qos.empty() ? defaultQosFile() : bench.qos);
  auto w = p.makeWriter<FaultCommand>();
  if (!w->waitMatched(kServiceAndRecorderReaders, match_timeout)) {
    err << "the bench on DDS domain " << bench.domain << " does not answer (" << w->matchedReaders() << " of "
        << kServiceAndRecorderReaders << " fault-command readers matched)\n";
    return false;
  }
  FaultCommand c = toIdl(cmd);
  if (!w->publish(c) || !w->waitAcknowledged(std::chrono::milliseconds(3000))) {
    err << "the fault command was not acknowledged by the bench on DDS domain " << bench.domain << "\n";
    return false;
  }
  return true;
}

}  // namespace scv::supervisor
