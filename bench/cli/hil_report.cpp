// scvbench report DIR... [--out DIR] [--title TEXT]: paper-like figures (gnuplot PNGs) and a
// Table-2-style table from recorded runs (scvbench run / scvbench closed-loop directories).
#include <charconv>
#include <cmath>
#include <iostream>
#include <optional>

#include "command.hpp"
#include "scv/hil/report.hpp"

namespace {

const char* kUsage =
    "usage: scvbench report RUN_DIR... [--out DIR] [--title TEXT] [--tmax S] [--label NAME=RUN_DIR ...]\n"
    "                       [--constrained]\n"
    "  Reads each run directory written by `scvbench run` or `scvbench closed-loop`\n"
    "  (plant_truth.csv, actuator_state.csv, control_command.csv, scenario.resolved.yaml) and writes\n"
    "  to DIR (default: report): overview.png (depth, pitch, fin, cavitator, planing force against\n"
    "  time, every run overlaid, legend = run name), one PNG per quantity (depth.png, pitch.png,\n"
    "  fin.png, cavitator.png, planing_force.png), table2.md and table2.csv (settling time,\n"
    "  overshoot, peak planing force, wall contacts, RMS depth error, recomputed from the CSVs with\n"
    "  the bench's metrics), data/*.dat and report.gp (the gnuplot script, for restyling).\n"
    "  A run's name is its directory's name; NAME=RUN_DIR names it explicitly. --tmax S plots\n"
    "  0 <= t <= S only (the table always covers the whole run).\n"
    "  --constrained adds constrained.png (depth, applied fin and cavitator deflections with the\n"
    "  travel limits of the first run's scenario) and constrained_rate.png (commanded rates\n"
    "  |u(k) - u(k-1)| / T with the rate limits); the other files are the same as without it.\n"
    "  Exit: 0 ok, 1 gnuplot failed / cannot write, 2 bad input (missing dir/file, malformed row:\n"
    "  the message names the file and line).\n";

int runReport(const std::vector<std::string>& args) {
  std::string out = "report", title;
  std::optional<double> t_max;
  bool constrained = false;
  std::vector<std::pair<std::string, std::string>> runs;  // (name, dir)
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
    if (a == "--constrained") {
      constrained = true;
      continue;
    }
    if (a == "--out" || a == "--title" || a == "--label" || a == "--tmax") {
      if (i + 1 >= args.size()) {
        std::cerr << "scvbench report: missing value after " << a << "\n" << kUsage;
        return scv::cli::kExitBadInput;
      }
      const std::string& v = args[++i];
      if (a == "--out") {
        out = v;
      } else if (a == "--title") {
        title = v;
      } else if (a == "--tmax") {
        double x = 0.0;
        const auto res = std::from_chars(v.data(), v.data() + v.size(), x);
        if (res.ec != std::errc() || res.ptr != v.data() + v.size() || !(x > 0) || !std::isfinite(x)) {
          std::cerr << "scvbench report: --tmax needs a number of seconds > 0, got '" << v << "'\n";
          return scv::cli::kExitBadInput;
        }
        t_max = x;
      } else {
        const auto eq = v.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == v.size()) {
          std::cerr << "scvbench report: --label needs NAME=RUN_DIR, got '" << v << "'\n";
          return scv::cli::kExitBadInput;
        }
        runs.emplace_back(v.substr(0, eq), v.substr(eq + 1));
      }
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "scvbench report: unknown option '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    } else {
      runs.emplace_back("", a);
    }
  }
  if (runs.empty()) {
    std::cerr << "scvbench report: no run directory given\n" << kUsage;
    return scv::cli::kExitBadInput;
  }
  std::vector<scv::hil::RunRecording> recs;
  try {
    for (const auto& [name, dir] : runs) recs.push_back(scv::hil::loadRunRecording(dir, name));
  } catch (const scv::hil::ReportInputError& e) {
    std::cerr << "scvbench report: " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  }
  try {
    scv::hil::ReportOptions opt;
    opt.out_dir = out;
    opt.title = title;
    opt.t_max = t_max;
    opt.constrained = constrained;
    const scv::hil::ReportFiles f = scv::hil::writeReport(recs, opt);
    std::cout << scv::hil::table2Markdown(recs);
    std::cout << "report: " << f.overview_png << ", " << f.panel_pngs.size() << " panel PNGs, " << f.table_md << ", "
              << f.table_csv;
    for (const auto& png : f.constrained_pngs) std::cout << ", " << png;
    std::cout << "\n";
    return scv::cli::kExitOk;
  } catch (const std::exception& e) {
    std::cerr << "scvbench report: " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
}

}  // namespace

SCV_REGISTER_COMMAND("report", "figures (gnuplot PNGs) and a Table-2-style table from recorded runs", &runReport);
