// scvbench closed-loop: a scenario's closed loop in one process, without DDS (scv::hil::InProcessLoop).
// Same plant, sensor, controller and actuator objects and the same tick order as the lockstep bench,
// and the same recording layout (CSV names and columns as `scvbench run`), so its numbers are the
// reference a lockstep run is compared with.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <optional>

#include "command.hpp"
#include "scv/common/config.hpp"
#include "scv/common/csv.hpp"
#include "scv/common/json.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

namespace {

const char* kUsage =
    "usage: scvbench closed-loop SCENARIO.yaml [--out DIR] [--set key=value ...]\n"
    "  Runs the scenario's closed loop in-process (no DDS) and writes to DIR (default\n"
    "  runs/<name>-closed-loop): plant_truth.csv, sensor_sample.csv, control_command.csv,\n"
    "  actuator_state.csv (the lockstep recording's columns), timing.csv (solve times: wall clock,\n"
    "  not deterministic), scenario.resolved.yaml and summary.json.\n"
    "  Exit: 0 completed, 1 the run failed, 2 bad input (scenario errors name file, key and line).\n";

// One CSV line per record, numbers in the shortest round-trip form (as the DDS recorder).
class Csv {
 public:
  Csv(const std::filesystem::path& path, const std::string& header) : out_(path) {
    if (!out_) throw std::runtime_error("cannot write " + path.string());
    out_ << header << '\n';
  }
  Csv& num(double v) { return sep() << scv::common::formatNumber(v), *this; }
  Csv& integer(long long v) { return sep() << v, *this; }
  Csv& text(const std::string& s) { return sep() << s, *this; }
  void end() {
    out_ << '\n';
    first_ = true;
    if (!out_) throw std::runtime_error("write error");
  }

 private:
  std::ostream& sep() {
    if (!first_) out_ << ',';
    first_ = false;
    return out_;
  }
  std::ofstream out_;
  bool first_ = true;
};

int runClosedLoop(const std::vector<std::string>& args) {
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
      if (a == "--out") out_dir = args[++i];
      else sets.push_back(args[++i]);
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
  std::unique_ptr<scv::hil::InProcessLoop> loop;
  try {
    scenario = scv::hil::loadScenario(*scenario_path, sets);
    loop = std::make_unique<scv::hil::InProcessLoop>(scenario);
  } catch (const scv::common::ConfigError& e) {
    std::cerr << "scvbench closed-loop: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "scvbench closed-loop: " << *scenario_path << ": " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  const std::filesystem::path dir = out_dir.value_or("runs/" + scenario.name + "-closed-loop");
  std::filesystem::create_directories(dir);
  {
    std::ofstream y(dir / "scenario.resolved.yaml");
    y << YAML::Dump(scenario.resolved) << '\n';
  }
  Csv truth(dir / "plant_truth.csv", "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,planing_force_N,contact,h_prime,pi1,pi3");
  Csv sensor(dir / "sensor_sample.csv", "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,z_valid,w_valid,theta_valid,q_valid");
  Csv command(dir / "control_command.csv",
              "t_s,tick,seq,source,step,computed,delta_f_rad,delta_c_rad,z_ref_m,status,iterations,cost_bound,deadline_missed");
  Csv actuator(dir / "actuator_state.csv",
               "t_s,tick,seq,source,delta_f_rad,delta_c_rad,fin_travel_sat,cav_travel_sat,fin_rate_sat,cav_rate_sat");
  Csv timing(dir / "timing.csv", "t_s,step,solve_time_ms");

  std::string error;
  try {
    loop->run([&](const scv::hil::TickRecord& r) {
      // In lockstep every service publishes exactly once per tick, so seq == tick.
      auto head = [&](Csv& c, const char* source) { c.num(r.t).integer(r.tick).integer(r.tick).text(source); };
      head(truth, "plant");
      for (int i = 0; i < 4; ++i) truth.num(r.truth[i]);
      truth.num(r.planing.force_N).integer(static_cast<int>(r.planing.contact)).num(r.planing.h).num(r.planing.pi1).num(r.planing.pi3);
      truth.end();
      head(sensor, "sensor-emulator");
      for (double v : r.sensor.value) sensor.num(v);
      for (bool v : r.sensor.valid) sensor.integer(v ? 1 : 0);
      sensor.end();
      head(command, "mpc");
      command.integer(r.control_index).integer(r.control_step ? 1 : 0).num(r.command.u[0]).num(r.command.u[1]);
      command.num(r.reference[0]).integer(static_cast<int>(r.command.status)).integer(r.command.iterations);
      command.num(r.command.cost_bound).integer(0);
      command.end();
      head(actuator, "actuator-gateway");
      actuator.num(r.actuator.applied[0]).num(r.actuator.applied[1]);
      for (bool v : r.actuator.travel_saturated) actuator.integer(v ? 1 : 0);
      for (bool v : r.actuator.rate_saturated) actuator.integer(v ? 1 : 0);
      actuator.end();
      if (r.control_step) {
        timing.num(r.t).integer(r.control_index).num(r.command.solve_time_ms);
        timing.end();
      }
    });
  } catch (const std::exception& e) {
    error = e.what();
  }

  // The metric fields first, then the run's, as `scvbench run` writes them.
  scv::common::Json summary = scv::hil::summaryToJson(loop->summary());
  summary.set("completed", error.empty());
  summary.set("failure", error.empty() ? scv::common::Json() : scv::common::Json(error));
  summary.set("scenario", scenario.name);
  summary.set("mode", "inprocess");
  summary.set("controller", scenario.controllerName());
  summary.set("ticks", scenario.ticks());
  summary.set("ticks_done", loop->ticksDone());
  summary.set("config", scv::hil::yamlToJson(scenario.resolved));
  scv::common::writeJsonFile((dir / "summary.json").string(), summary);
  if (!error.empty()) {
    std::cerr << "scvbench closed-loop: run failed at tick " << loop->ticksDone() << ": " << error << "\n";
    return scv::cli::kExitFailed;
  }
  std::cout << "closed-loop " << scenario.name << ": " << loop->ticksDone() << " ticks; results in " << dir.string()
            << " (summary.json)\n";
  return scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("closed-loop", "runs a scenario's closed loop in-process, without DDS (reference numbers)",
                     &runClosedLoop);
