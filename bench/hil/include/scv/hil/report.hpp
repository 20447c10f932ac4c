#pragma once
// `scvbench report`: figures and a Table-2-style table from recorded runs.
//
// A run directory is what `scvbench run` (DDS bench) or `scvbench closed-loop` (in-process) writes:
//   plant_truth.csv      t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,planing_force_N,contact,...
//   control_command.csv  t_s,tick,seq,source,step,computed,delta_f_rad,delta_c_rad,z_ref_m,status,...,deadline_missed
//   actuator_state.csv   t_s,tick,seq,source,delta_f_rad,delta_c_rad,...
//   scenario.resolved.yaml   the resolved scenario (reference, mode, mpc.controller, mpc.horizon)
// The table's numbers are recomputed from these files with scv::hil::RunMetrics, pairing each
// computed command with the plant truth it was computed for exactly as the bench does for
// summary.json (same tick in lockstep; the newest truth at or before the command in realtime), so
// that summary.json and the report cannot disagree (one implementation of the metrics).
#include <array>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "scv/hil/metrics.hpp"
#include "scv/hil/reference.hpp"

namespace scv::hil {

// Bad input: a missing directory or file, a missing column, a malformed row or a bad value.
// what() = "<file>:<line>: <reason>" (line 0 when not about a line). The CLI exits 2.
class ReportInputError : public std::runtime_error {
 public:
  ReportInputError(std::string file, int line, std::string reason);
  std::string file;
  int line;
  std::string reason;
};

// One recorded run, as plotted and tabulated.
struct RunRecording {
  std::string name;  // legend / table label (default: the directory's name)
  std::string dir;
  std::string scenario;    // scenario name from scenario.resolved.yaml
  std::string mode;        // lockstep | realtime
  std::string controller;  // mpc.controller
  int horizon = 0;         // mpc.horizon
  ReferenceSpec reference;
  // plant_truth.csv, one entry per row (bench tick), in file order
  std::vector<double> t, z, w, theta, q, planing_force, contact;
  // actuator_state.csv: applied deflections, rad
  std::vector<double> act_t, delta_f, delta_c;
  RunSummary summary;  // RunMetrics over the computed commands (see above)
  // The scenario's actuator limits (scenario.resolved.yaml actuator.fin / actuator.cavitator) and
  // control period, drawn by the constrained figure set.
  struct ChannelLimits {
    bool travel_limit = false;
    double travel_min_rad = -0.5, travel_max_rad = 0.5;
    bool rate_limit = false;
    double rate_max_rad_s = 10.0;
  };
  std::array<ChannelLimits, 2> limits;
  double control_period_s = 0.008;
};

// Reads DIR (throws ReportInputError). name: the label; empty -> DIR's last path component.
RunRecording loadRunRecording(const std::string& dir, const std::string& name = "");

// The Table-2 rows: run, scenario, controller, N, settling time (s), overshoot (%), peak planing
// force (N), wall contacts, RMS depth error (m), fallback steps (controller steps with status
// fallback / infeasible / timeout: the last certified law was applied). Absent values ("null" in summary.json): "n/a"
// in Markdown, an empty cell in CSV.
std::string table2Markdown(const std::vector<RunRecording>& runs);
std::string table2Csv(const std::vector<RunRecording>& runs);

struct ReportOptions {
  std::string out_dir = "report";
  std::string title;                // figure title; empty -> the runs' scenario names
  std::string gnuplot = "gnuplot";  // the plotting program (Debian gnuplot-nox)
  std::optional<double> t_max;      // plot t in [0, t_max] only (the table always uses the whole run)
  // Also the constrained figure set (appended; the other files are the same as without it):
  // constrained.png (depth with the reference, the applied fin and cavitator deflections with the
  // travel limits) and constrained_rate.png (the commanded deflection rates |u(k) - u(k-1)| / T with
  // the rate limits), from control_command.csv's computed commands; data/<k>-cmd.dat.
  bool constrained = false;
};

struct ReportFiles {
  std::string overview_png;             // the paper-like figure: 6 panels, every run overlaid
  std::vector<std::string> panel_pngs;  // depth, pitch, fin, cavitator, planing force (one each)
  std::string table_md, table_csv;
  std::string gnuplot_script;                 // kept for reruns / restyling
  std::vector<std::string> constrained_pngs;  // constrained.png, constrained_rate.png (opt.constrained)
};

// Writes OUT/: data/<k>.dat (the plotted columns of run k), report.gp, overview.png, depth.png,
// pitch.png, fin.png, cavitator.png, planing_force.png, table2.md, table2.csv.
// std::runtime_error if gnuplot cannot be run or fails (its messages are included), or OUT cannot
// be written; std::invalid_argument for an empty run list.
ReportFiles writeReport(const std::vector<RunRecording>& runs, const ReportOptions& opt);

// "pngcairo" when the installed gnuplot has it (antialiased), else "png" (libgd).
std::string gnuplotPngTerminal(const std::string& gnuplot = "gnuplot");

}  // namespace scv::hil
