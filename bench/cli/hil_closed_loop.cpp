// scvbench closed-loop: a scenario's closed loop in one process, without DDS (scv::hil::InProcessLoop).
// Same plant, sensor, controller and actuator objects and the same tick order as the lockstep bench,
// and the same recording layout (CSV names and columns as `scvbench run`), so its numbers are the
// reference a lockstep run is compared with.
#include <iostream>
#include <optional>

#include "command.hpp"
#include "scv/common/config.hpp"
#include "scv/hil/closed_loop_run.hpp"
#include "scv/hil/scenario.hpp"

namespace {

const char* kUsage =
    "usage: scvbench closed-loop SCENARIO.yaml [--out DIR] [--set key=value ...]\n"
    "  Runs the scenario's closed loop in-process (no DDS) and writes to DIR (default\n"
    "  runs/<name>-closed-loop): plant_truth.csv, sensor_sample.csv, control_command.csv,\n"
    "  actuator_state.csv (the lockstep recording's columns), timing.csv (solve times: wall clock,\n"
    "  not deterministic), scenario.resolved.yaml and summary.json. DIR is new, empty, or an earlier\n"
    "  run's (its *.csv, summary.json and scenario.resolved.yaml are removed first); any other\n"
    "  directory is refused.\n"
    "  Exit: 0 completed, 1 the run failed, 2 bad input (scenario errors name file, key and line).\n";

int runClosedLoopCommand(const std::vector<std::string>& args) {
  std::optional<std::string> scenario_path, out_dir;
  std::vector<std::string> sets;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
    if (a == "--out" || a == "--set") {
      if (i + 1 >= args.size()) {
        std::cerr << "scvbench closed-loop: missing value after " << a << "\n" << kUsage;
        return scv::cli::kExitBadInput;
      }
      if (a == "--out" && scv::cli::emptyOutDir("closed-loop", args[i + 1])) return scv::cli::kExitBadInput;
      if (a == "--out")
        out_dir = args[++i];
      else
        sets.push_back(args[++i]);
    } else if (!a.empty() && a[0] != '-' && !scenario_path) {
      scenario_path = a;
    } else {
      std::cerr << "scvbench closed-loop: unexpected argument '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    }
  }
  if (!scenario_path) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }

  scv::hil::Scenario scenario;
  try {
    scenario = scv::hil::loadScenario(*scenario_path, sets);
    const std::string dir = out_dir.value_or("runs/" + scenario.name + "-closed-loop");
    const scv::hil::ClosedLoopResult r = scv::hil::runClosedLoop(scenario, dir);
    if (!r.summary_error.empty())
      std::cerr << "scvbench closed-loop: cannot write summary.json: " << r.summary_error << "\n";
    if (!r.completed) {
      std::cerr << "scvbench closed-loop: run failed at tick " << r.ticks_done << ": " << r.error
                << "; recorded up to then in " << dir << "\n";
      return scv::cli::kExitFailed;
    }
    if (!r.summary_error.empty()) return scv::cli::kExitFailed;
    std::cout << "closed-loop " << scenario.name << ": " << r.ticks_done << " ticks; results in " << dir
              << " (summary.json)\n";
    return scv::cli::kExitOk;
  } catch (const scv::common::ConfigError& e) {
    std::cerr << "scvbench closed-loop: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "scvbench closed-loop: " << *scenario_path << ": " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
}

}  // namespace

SCV_REGISTER_COMMAND("closed-loop", "runs a scenario's closed loop in-process, without DDS (reference numbers)",
                     &runClosedLoopCommand);
