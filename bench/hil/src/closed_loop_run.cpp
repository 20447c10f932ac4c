#include "scv/hil/closed_loop_run.hpp"

#include <filesystem>
#include <sstream>
#include <stdexcept>

#include "scv/common/csv.hpp"
#include "scv/common/json.hpp"
#include "scv/common/line_file.hpp"
#include "scv/common/run_dir.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/verdict.hpp"

namespace scv::hil {
namespace {

// One CSV line per record, numbers in the shortest round-trip form (as the DDS recorder), written
// through scv::common::LineFile: whole lines, every write checked; the first error ends the run
// naming the file, which keeps what was recorded up to its last whole line.
class Csv {
 public:
  Csv(const std::filesystem::path& path, const std::string& header) : out_(path.string()) {
    out_.writeLine(header);
    check();
  }
  Csv& num(double v) { return sep() += scv::common::formatNumber(v), *this; }
  Csv& integer(long long v) { return sep() += std::to_string(v), *this; }
  Csv& text(const std::string& s) { return sep() += s, *this; }
  void end() {
    out_.writeLine(line_);
    line_.clear();
    first_ = true;
    check();
  }
  void close() {
    out_.close();
    check();
  }

 private:
  void check() {
    if (out_.failed()) throw std::runtime_error("cannot record " + out_.error());
  }
  std::string& sep() {
    if (!first_) line_ += ',';
    first_ = false;
    return line_;
  }
  scv::common::LineFile out_;
  std::string line_;
  bool first_ = true;
};

}  // namespace

ClosedLoopResult runClosedLoop(const Scenario& scenario, const std::string& out_dir) {
  InProcessLoop loop(scenario);  // configuration errors surface here, before anything is written
  const std::filesystem::path dir(out_dir);
  scv::common::prepareRunDir(dir);
  {
    // As `scvbench run` writes it: `file` and `vehicle_file` are not scenario keys, so they go in a
    // comment and the file can be loaded again as a scenario.
    YAML::Node copy = YAML::Clone(scenario.resolved);
    copy.remove("file");
    copy.remove("vehicle_file");
    std::ostringstream y;
    y << "# Fully resolved scenario written by scvbench closed-loop from " << scenario.file << " (vehicle base "
      << (scenario.vehicle_file.empty() ? "built-in defaults" : scenario.vehicle_file) << ")\n"
      << YAML::Dump(copy) << '\n';
    scv::common::writeWholeFile((dir / "scenario.resolved.yaml").string(), y.str());
  }
  // held until the recordings are closed: a run that fills the disk still writes its summary.json
  scv::common::SummaryReserve summary_space(dir);
  Csv truth(dir / "plant_truth.csv",
            "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,planing_force_N,contact,h_prime,pi1,pi3");
  Csv sensor(dir / "sensor_sample.csv",
             "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,z_valid,w_valid,theta_valid,q_valid");
  Csv command(
      dir / "control_command.csv",
      "t_s,tick,seq,source,step,computed,delta_f_rad,delta_c_rad,z_ref_m,status,iterations,cost_bound,deadline_missed");
  Csv actuator(dir / "actuator_state.csv",
               "t_s,tick,seq,source,delta_f_rad,delta_c_rad,fin_travel_sat,cav_travel_sat,fin_rate_sat,cav_rate_sat");
  Csv timing(dir / "timing.csv", "t_s,step,solve_time_ms");

  std::string error;
  try {
    loop.run([&](const scv::hil::TickRecord& r) {
      // In lockstep every service publishes exactly once per tick, so seq == tick.
      auto head = [&](Csv& c, const char* source) { c.num(r.t).integer(r.tick).integer(r.tick).text(source); };
      head(truth, "plant");
      for (int i = 0; i < 4; ++i) truth.num(r.truth[i]);
      truth.num(r.planing.force_N)
          .integer(static_cast<int>(r.planing.contact))
          .num(r.planing.h)
          .num(r.planing.pi1)
          .num(r.planing.pi3);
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
  for (Csv* c : {&truth, &sensor, &command, &actuator, &timing}) {
    try {
      c->close();
    } catch (const std::exception& e) {
      if (error.empty()) error = e.what();
    }
  }
  summary_space.release();

  // The metric fields first, then the run's, as `scvbench run` writes them.
  scv::common::Json summary = scv::hil::summaryToJson(loop.summary());
  scv::hil::RunOutcome outcome;
  outcome.completed = error.empty();
  outcome.failure = error;
  outcome.control_steps = loop.summary().control_steps;
  outcome.ticks_done = loop.ticksDone();
  outcome.sensor_decimation = scenario.sensor_decimation;
  outcome.unattributed = loop.faultLedger().unattributed();
  const scv::hil::RunVerdict verdict = scv::hil::judgeRun(outcome);
  summary.set("completed", error.empty());
  summary.set("failure", error.empty() ? scv::common::Json() : scv::common::Json(error));
  scv::hil::setVerdict(summary, verdict);
  summary.set("scenario", scenario.name);
  summary.set("mode", "inprocess");
  summary.set("controller", scenario.controllerName());
  summary.set("ticks", scenario.ticks());
  summary.set("ticks_done", loop.ticksDone());
  summary.set("faults", loop.faultLedger().toJson());
  summary.set("unattributed_detections", loop.faultLedger().unattributedJson());
  summary.set("config", scv::hil::yamlToJson(scenario.resolved));
  ClosedLoopResult r;
  try {
    scv::common::writeJsonFile((dir / "summary.json").string(), summary);
  } catch (const std::exception& e) {
    r.summary_error = e.what();
  }
  r.completed = error.empty();
  r.error = error;
  r.ticks_done = loop.ticksDone();
  r.summary = loop.summary();
  r.verdict = verdict.verdict;
  return r;
}

}  // namespace scv::hil
