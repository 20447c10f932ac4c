// scvbench summary RUN_DIR...: the figures of a run's summary.json in a few lines (settling,
// overshoot, planing force, solve times, deadline misses, completion), for a person at a terminal.
// Reads what `scvbench run` and `scvbench closed-loop` write; a key a run does not have is "n/a".
#include <yaml-cpp/yaml.h>

#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>

#include "command.hpp"

namespace {

const char* kUsage =
    "usage: scvbench summary RUN_DIR...\n"
    "  Prints each run's summary.json (written by `scvbench run` or `scvbench closed-loop`) as text:\n"
    "  scenario, controller, mode, ticks done, completed or failed, settling time, overshoot, peak\n"
    "  planing force and wall contacts, RMS depth error, solve time p50/p99/max, deadline misses, the\n"
    "  largest commanded deflection and rate, the steps the actuator clipped, the statuses other than ok.\n"
    "  Exit: 0 ok, 2 bad input (no summary.json, or one that is not JSON: the message names the file\n"
    "  and line).\n";

std::string number(const YAML::Node& n, const char* fmt) {
  if (!n || n.IsNull() || !n.IsScalar()) return "n/a";
  double v = 0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    return "n/a";
  }
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

std::string text(const YAML::Node& n) { return n && n.IsScalar() ? n.as<std::string>() : std::string("n/a"); }

void print(const std::string& dir, const YAML::Node& s) {
  const YAML::Node cfg = s["config"];
  std::string controller = text(s["controller"]);
  if (controller == "n/a" && cfg && cfg["mpc"]) controller = text(cfg["mpc"]["controller"]);
  const bool completed = s["completed"] && s["completed"].as<bool>(false);
  std::cout << dir << ": " << text(s["scenario"]) << ", " << controller << ", " << text(s["mode"]) << ", "
            << text(s["ticks_done"]) << " of " << text(s["ticks"]) << " ticks, "
            << (completed ? std::string("completed") : "FAILED (" + text(s["failure"]) + ")") << "\n";
  std::cout << "  settling time       " << number(s["settling_time_s"], "%.3f") << " s\n"
            << "  overshoot           " << number(s["overshoot_pct"], "%.2f") << " %\n"
            << "  peak planing force  " << number(s["peak_planing_force_N"], "%.1f") << " N ("
            << text(s["wall_contacts"]) << " wall contacts)\n"
            << "  RMS depth error     " << number(s["rms_depth_error_m"], "%.4f") << " m\n";
  const YAML::Node t = s["solve_time_ms"];
  std::cout << "  solve time          p50 " << number(t["p50"], "%.3f") << " ms, p99 " << number(t["p99"], "%.3f")
            << " ms, max " << number(t["max"], "%.3f") << " ms\n";
  std::cout << "  deadline misses     " << text(s["deadline_misses"]);
  if (const YAML::Node by = s["deadline_misses_by_service"]; by && by.IsMap()) {
    std::string sep = " (";
    for (const auto& kv : by) {
      std::cout << sep << kv.first.as<std::string>() << " " << text(kv.second);
      sep = ", ";
    }
    std::cout << ")";
  }
  std::cout << "\n";
  // the actuators: the largest commanded deflection and rate per channel, and the control steps in
  // which the actuator model had to clip (0 for a controller that respects the limits)
  auto pair = [&](const YAML::Node& n, const char* fmt) {
    return n && n.IsSequence() && n.size() == 2 ? number(n[0], fmt) + " / " + number(n[1], fmt) : std::string("n/a");
  };
  std::cout << "  max |delta| f / c   " << pair(s["max_abs_delta_rad"], "%.3f") << " rad, rate "
            << pair(s["max_abs_delta_rate_rad_s"], "%.2f") << " rad/s, " << text(s["actuator_clipped_steps"])
            << " clipped steps\n";
  if (const YAML::Node st = s["controller_status"]; st && st.IsMap()) {
    std::string line;
    for (const auto& kv : st)
      if (kv.first.as<std::string>() != "ok" && kv.second.as<long>(0) > 0)
        line += (line.empty() ? "" : ", ") + kv.first.as<std::string>() + " " + kv.second.as<std::string>();
    std::cout << "  statuses (not ok)   " << (line.empty() ? std::string("none") : line) << "\n";
  }
}

int runSummary(const std::vector<std::string>& args) {
  if (args.empty()) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
  // Every file is read before anything is printed, so bad input prints nothing but its message.
  std::vector<YAML::Node> summaries;
  for (const auto& dir : args) {
    const std::string file = dir + "/summary.json";
    try {
      summaries.push_back(YAML::LoadFile(file));
    } catch (const YAML::BadFile&) {
      std::cerr << "scvbench summary: " << file << ": cannot read (not a run directory?)\n";
      return scv::cli::kExitBadInput;
    } catch (const YAML::Exception& e) {
      std::cerr << "scvbench summary: " << file << ":" << e.mark.line + 1 << ": not JSON: " << e.msg << "\n";
      return scv::cli::kExitBadInput;
    } catch (const std::exception& e) {  // e.g. a directory named summary.json
      std::cerr << "scvbench summary: " << file << ": cannot read: " << e.what() << "\n";
      return scv::cli::kExitBadInput;
    }
    if (!summaries.back().IsMap()) {
      std::cerr << "scvbench summary: " << file << ":1: not a JSON object\n";
      return scv::cli::kExitBadInput;
    }
  }
  for (std::size_t i = 0; i < args.size(); ++i) print(args[i], summaries[i]);
  return scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("summary", "a run's summary.json as text (settling, overshoot, solve times, misses)", &runSummary);
