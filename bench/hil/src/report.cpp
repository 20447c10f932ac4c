#include "scv/hil/report.hpp"

#include <yaml-cpp/yaml.h>

#include <sys/wait.h>
#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "scv/common/csv.hpp"

namespace scv::hil {

namespace fs = std::filesystem;

ReportInputError::ReportInputError(std::string f, int l, std::string r)
    : std::runtime_error(f + ":" + std::to_string(l) + ": " + r), file(std::move(f)), line(l), reason(std::move(r)) {}

namespace {

// ---- CSV with text columns (the recorder's `source` column), strict ------------------------------

// Splits one line into cells (RFC 4180 quotes). Returns false on an unterminated quote.
bool splitCsvLine(const std::string& line, std::vector<std::string>& cells) {
  cells.clear();
  std::string cur;
  bool quoted = false, in_quotes = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (in_quotes) {
      if (c == '"') {
        if (i + 1 < line.size() && line[i + 1] == '"') {
          cur += '"';
          ++i;
        } else {
          in_quotes = false;
        }
      } else {
        cur += c;
      }
    } else if (c == '"' && cur.empty() && !quoted) {
      in_quotes = quoted = true;
    } else if (c == ',') {
      cells.push_back(cur);
      cur.clear();
      quoted = false;
    } else {
      cur += c;
    }
  }
  if (in_quotes) return false;
  cells.push_back(cur);
  return true;
}

// The numeric columns a reader asks for, row by row, with the line number of each row.
struct NumericCsv {
  std::string file;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  std::vector<int> lines;
  std::vector<double> col(std::size_t c) const {
    std::vector<double> v;
    v.reserve(rows.size());
    for (const auto& r : rows) v.push_back(r[c]);
    return v;
  }
};

NumericCsv readNumericColumns(const fs::path& path, const std::vector<std::string>& wanted) {
  const std::string file = path.string();
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ReportInputError(file, 0, fs::exists(path) ? "cannot read the file" : "missing file");
  NumericCsv out;
  out.file = file;
  out.columns = wanted;
  std::string line;
  std::vector<std::string> cells;
  int lineno = 0;
  std::vector<std::size_t> index;
  std::size_t ncols = 0;
  bool have_header = false;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    if (!have_header && line[0] == '#') continue;  // comment lines before the header
    if (!splitCsvLine(line, cells)) throw ReportInputError(file, lineno, "unterminated quoted field");
    if (!have_header) {
      have_header = true;
      ncols = cells.size();
      for (const std::string& w : wanted) {
        const auto it = std::find(cells.begin(), cells.end(), w);
        if (it == cells.end()) throw ReportInputError(file, lineno, "missing column '" + w + "'");
        index.push_back(static_cast<std::size_t>(it - cells.begin()));
      }
      continue;
    }
    if (cells.size() != ncols)
      throw ReportInputError(file, lineno,
                             "expected " + std::to_string(ncols) + " cells, found " + std::to_string(cells.size()));
    std::vector<double> row;
    row.reserve(wanted.size());
    for (std::size_t k = 0; k < wanted.size(); ++k) {
      std::string s = cells[index[k]];
      while (!s.empty() && s.front() == ' ') s.erase(s.begin());
      while (!s.empty() && s.back() == ' ') s.pop_back();
      double v = 0.0;
      const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
      if (s.empty() || res.ec != std::errc() || res.ptr != s.data() + s.size())
        throw ReportInputError(file, lineno, "column '" + wanted[k] + "': not a number '" + s + "'");
      if (!std::isfinite(v))
        throw ReportInputError(file, lineno, "column '" + wanted[k] + "': non-finite value '" + s + "'");
      row.push_back(v);
    }
    out.rows.push_back(std::move(row));
    out.lines.push_back(lineno);
  }
  if (!have_header) throw ReportInputError(file, lineno, "empty file (no header)");
  return out;
}

// ---- scenario.resolved.yaml ----------------------------------------------------------------------

int yamlLine(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

double yamlNumber(const YAML::Node& parent, const char* key, double def, const std::string& file, const char* where) {
  const YAML::Node n = parent[key];
  if (!n.IsDefined() || n.IsNull()) return def;
  try {
    const double v = n.as<double>();
    if (!std::isfinite(v)) throw YAML::Exception(n.Mark(), "non-finite");
    return v;
  } catch (const YAML::Exception&) {
    throw ReportInputError(file, yamlLine(n), std::string("key '") + where + "." + key + "': expected a finite number");
  }
}

std::string yamlString(const YAML::Node& parent, const char* key, const std::string& def) {
  const YAML::Node n = parent[key];
  if (!n.IsDefined() || n.IsNull() || !n.IsScalar()) return def;
  return n.Scalar();
}

void readResolvedScenario(const fs::path& path, RunRecording& r) {
  const std::string file = path.string();
  if (!fs::exists(path)) throw ReportInputError(file, 0, "missing file (written by scvbench run / closed-loop)");
  YAML::Node root;
  try {
    root = YAML::LoadFile(file);
  } catch (const YAML::Exception& e) {
    throw ReportInputError(file, e.mark.line >= 0 ? e.mark.line + 1 : 0, "malformed YAML: " + e.msg);
  }
  if (!root.IsMap()) throw ReportInputError(file, 1, "a resolved scenario must be a YAML map");
  r.scenario = yamlString(root, "name", "");
  r.mode = yamlString(root, "mode", "lockstep");
  if (r.mode != "lockstep" && r.mode != "realtime")
    throw ReportInputError(file, yamlLine(root["mode"]),
                           "key 'mode': expected lockstep or realtime, got '" + r.mode + "'");
  const YAML::Node ref = root["reference"];
  if (!ref.IsDefined() || !ref.IsMap()) throw ReportInputError(file, yamlLine(root), "missing map 'reference'");
  ReferenceSpec s;
  s.type = yamlString(ref, "type", "step");
  if (s.type != "step" && s.type != "sine" && s.type != "constant")
    throw ReportInputError(file, yamlLine(ref["type"]), "key 'reference.type': expected step, sine or constant");
  s.offset_m = yamlNumber(ref, "offset_m", 0.0, file, "reference");
  s.start_s = yamlNumber(ref, "start_s", 0.0, file, "reference");
  s.amplitude_m = s.type == "constant" ? 0.0 : yamlNumber(ref, "amplitude_m", 1.0, file, "reference");
  s.frequency_hz = yamlNumber(ref, "frequency_hz", 1.0, file, "reference");
  r.reference = s;
  const YAML::Node mpc = root["mpc"];
  r.controller = mpc.IsMap() ? yamlString(mpc, "controller", "?") : "?";
  r.horizon = mpc.IsMap() ? static_cast<int>(yamlNumber(mpc, "horizon", 0.0, file, "mpc")) : 0;
  r.control_period_s = yamlNumber(root, "control_period_s", 0.008, file, "");
  const YAML::Node act = root["actuator"];
  for (int c = 0; c < 2; ++c) {
    const char* name = c == 0 ? "fin" : "cavitator";
    const YAML::Node ch = act.IsMap() ? act[name] : YAML::Node();
    if (!ch.IsDefined() || !ch.IsMap()) continue;
    auto& l = r.limits[static_cast<std::size_t>(c)];
    const std::string where = std::string("actuator.") + name;
    l.travel_limit = yamlString(ch, "travel_limit", "false") == "true";
    l.rate_limit = yamlString(ch, "rate_limit", "false") == "true";
    l.travel_min_rad = yamlNumber(ch, "travel_min_rad", l.travel_min_rad, file, where.c_str());
    l.travel_max_rad = yamlNumber(ch, "travel_max_rad", l.travel_max_rad, file, where.c_str());
    l.rate_max_rad_s = yamlNumber(ch, "rate_max_rad_s", l.rate_max_rad_s, file, where.c_str());
  }
}

// ---- formatting -----------------------------------------------------------------------------------

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string shortest(double v) { return scv::common::formatNumber(v); }

std::string gnuplotQuote(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') o += '\\';
    o += c;
  }
  return o + "\"";
}

// Runs a command, returns its exit status and combined output.
int runCapture(const std::string& cmd, std::string& output) {
  output.clear();
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return -1;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) output.append(buf.data(), n);
  const int st = ::pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

std::string shellQuote(const std::string& s) {
  std::string o = "'";
  for (char c : s) {
    if (c == '\'')
      o += "'\\''";
    else
      o += c;
  }
  return o + "'";
}

}  // namespace

RunRecording loadRunRecording(const std::string& dir_arg, const std::string& name) {
  const fs::path dir(dir_arg);
  if (!fs::is_directory(dir))
    throw ReportInputError(dir_arg, 0, fs::exists(dir) ? "not a directory" : "missing run directory");
  RunRecording r;
  r.dir = dir_arg;
  r.name = name;
  if (r.name.empty()) {
    fs::path p = dir;
    if (p.filename().empty()) p = p.parent_path();  // "runs/a/" -> "a"
    r.name = p.filename().string();
  }
  readResolvedScenario(dir / "scenario.resolved.yaml", r);

  const NumericCsv truth = readNumericColumns(
      dir / "plant_truth.csv", {"t_s", "tick", "z_m", "w_mps", "theta_rad", "q_radps", "planing_force_N", "contact"});
  if (truth.rows.empty()) throw ReportInputError(truth.file, 0, "no rows (the run recorded nothing)");
  r.t = truth.col(0);
  r.z = truth.col(2);
  r.w = truth.col(3);
  r.theta = truth.col(4);
  r.q = truth.col(5);
  r.planing_force = truth.col(6);
  r.contact = truth.col(7);
  for (std::size_t i = 1; i < r.t.size(); ++i)
    if (r.t[i] < r.t[i - 1]) throw ReportInputError(truth.file, truth.lines[i], "time t_s decreases");

  const NumericCsv act = readNumericColumns(dir / "actuator_state.csv", {"t_s", "delta_f_rad", "delta_c_rad"});
  r.act_t = act.col(0);
  r.delta_f = act.col(1);
  r.delta_c = act.col(2);

  const NumericCsv cmd =
      readNumericColumns(dir / "control_command.csv", {"t_s", "tick", "computed", "status", "deadline_missed"});
  // Solve times (wall clock) live in timing.csv; optional for the table (not a Table-2 quantity).
  const fs::path timing = dir / "timing.csv";
  std::map<double, double> solve_ms_at_t;
  if (fs::exists(timing)) {
    const NumericCsv tm = readNumericColumns(timing, {"t_s", "solve_time_ms"});
    for (const auto& row : tm.rows) solve_ms_at_t[row[0]] = row[1];
  }

  // Truth rows by tick (lockstep) and in time order (realtime), as the bench pairs them.
  std::map<long long, std::size_t> truth_at_tick;
  for (std::size_t i = 0; i < truth.rows.size(); ++i) truth_at_tick.emplace(std::llround(truth.rows[i][1]), i);
  RunMetrics metrics(r.reference);
  ReferenceGenerator ref(r.reference);
  std::size_t ti = 0;
  for (std::size_t c = 0; c < cmd.rows.size(); ++c) {
    const auto& row = cmd.rows[c];
    if (row[2] != 0.0 && row[2] != 1.0)
      throw ReportInputError(cmd.file, cmd.lines[c], "column 'computed': expected 0 or 1");
    if (row[2] == 0.0) continue;
    const double t = row[0];
    std::optional<std::size_t> k;
    if (r.mode == "lockstep") {
      const auto it = truth_at_tick.find(std::llround(row[1]));
      if (it != truth_at_tick.end()) k = it->second;
    } else {
      while (ti + 1 < r.t.size() && r.t[ti + 1] <= t) ++ti;
      if (ti < r.t.size() && r.t[ti] <= t) k = ti;
    }
    if (!k) continue;  // as the bench: a command without its truth is not counted
    const int status = static_cast<int>(std::llround(row[3]));
    if (status < 0 || status > 5 || row[3] != status)
      throw ReportInputError(cmd.file, cmd.lines[c], "column 'status': unknown controller status");
    MetricsSample m;
    m.t = t;
    m.truth = Vec4(r.z[*k], r.w[*k], r.theta[*k], r.q[*k]);
    m.reference = ref.at(t);
    m.planing_force_N = r.planing_force[*k];
    m.contact = r.contact[*k] != 0.0;
    m.status = static_cast<scv::control::ControllerStatus>(status);
    const auto st = solve_ms_at_t.find(t);
    m.solve_time_ms = st == solve_ms_at_t.end() ? 0.0 : st->second;
    m.deadline_miss = row[4] != 0.0;
    metrics.add(m);
  }
  r.summary = metrics.summary();
  return r;
}

namespace {
struct TableRow {
  std::string run, scenario, controller, horizon;
  std::optional<double> settling, overshoot, rms;
  double peak = 0.0;
  long contacts = 0;
  long fallbacks = 0;  // steps that did not apply this step's optimum (fallback, infeasible, timeout)
};
TableRow tableRow(const RunRecording& r) {
  TableRow t;
  t.run = r.name;
  t.scenario = r.scenario;
  t.controller = r.controller;
  // lmi-ordinary and sfc have no free control moves whatever mpc.horizon says.
  t.horizon = (r.controller == "lmi-ordinary" || r.controller == "sfc") ? "0" : std::to_string(r.horizon);
  t.settling = r.summary.settling_time_s;
  t.overshoot = r.summary.overshoot_pct;
  t.rms = r.summary.rms_depth_error_m;
  t.peak = r.summary.peak_planing_force_N;
  t.contacts = r.summary.wall_contacts;
  for (const char* k : {"fallback", "infeasible", "timeout"}) {
    const auto it = r.summary.status_counts.find(k);
    if (it != r.summary.status_counts.end()) t.fallbacks += it->second;
  }
  return t;
}
std::string fmtOptional(const std::optional<double>& v, int digits, const char* none) {
  return v ? fixed(*v, digits) : std::string(none);
}
std::string csvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string o = "\"";
  for (char c : s) o += c == '"' ? std::string("\"\"") : std::string(1, c);
  return o + "\"";
}
}  // namespace

std::string table2Markdown(const std::vector<RunRecording>& runs) {
  std::ostringstream o;
  o << "| run | scenario | controller | N | settling time (s) | overshoot (%) | peak planing force (N) | "
       "wall contacts | RMS depth error (m) | fallback steps |\n";
  o << "| --- | --- | --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |\n";
  for (const auto& r : runs) {
    const TableRow t = tableRow(r);
    o << "| " << t.run << " | " << t.scenario << " | " << t.controller << " | " << t.horizon << " | "
      << fmtOptional(t.settling, 3, "n/a") << " | " << fmtOptional(t.overshoot, 2, "n/a") << " | " << fixed(t.peak, 1)
      << " | " << t.contacts << " | " << fmtOptional(t.rms, 4, "n/a") << " | " << t.fallbacks << " |\n";
  }
  return o.str();
}

std::string table2Csv(const std::vector<RunRecording>& runs) {
  std::ostringstream o;
  o << "run,scenario,controller,N,settling_time_s,overshoot_pct,peak_planing_force_N,wall_contacts,rms_depth_error_m,"
       "fallback_steps\n";
  for (const auto& r : runs) {
    const TableRow t = tableRow(r);
    // Full precision (shortest round trip) in the CSV: it is for tools, the Markdown for people.
    o << csvCell(t.run) << ',' << csvCell(t.scenario) << ',' << csvCell(t.controller) << ',' << t.horizon << ','
      << (t.settling ? shortest(*t.settling) : "") << ',' << (t.overshoot ? shortest(*t.overshoot) : "") << ','
      << shortest(t.peak) << ',' << t.contacts << ',' << (t.rms ? shortest(*t.rms) : "") << ',' << t.fallbacks << '\n';
  }
  return o.str();
}

std::string gnuplotPngTerminal(const std::string& gnuplot) {
  std::string out;
  const int rc = runCapture(shellQuote(gnuplot) + " -e " + shellQuote("set terminal"), out);
  if (rc == 0 && out.find("pngcairo") != std::string::npos) return "pngcairo";
  return "png";
}

namespace {
// The constrained figure set (ReportOptions::constrained): appended to the script after every
// other figure, so that those stay as they are without it.
void writeConstrainedFigures(const std::vector<RunRecording>& runs, const ReportOptions& opt, const fs::path& out,
                             const std::string& title, const std::string& term, const std::string& font, bool cairo,
                             const std::vector<std::string>& data_files, std::ostringstream& gp, ReportFiles& files) {
  constexpr double kDeg = 180.0 / M_PI;
  std::vector<std::string> cmd_files;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunRecording& r = runs[k];
    const NumericCsv cmd =
        readNumericColumns(fs::path(r.dir) / "control_command.csv", {"t_s", "computed", "delta_f_rad", "delta_c_rad"});
    const fs::path p = out / "data" / (std::to_string(k) + "-cmd.dat");
    std::ofstream f(p);
    if (!f) throw std::runtime_error("cannot write " + p.string());
    f << "# " << r.name << " (" << r.dir
      << "): computed commands\n# t_s delta_f_cmd_deg delta_c_cmd_deg rate_f_deg_s rate_c_deg_s (|u(k) - u(k-1)| / "
         "T)\n";
    std::optional<std::array<double, 2>> prev;
    for (const auto& row : cmd.rows) {
      if (row[1] == 0.0) continue;
      f << shortest(row[0]) << ' ' << shortest(row[2] * kDeg) << ' ' << shortest(row[3] * kDeg);
      for (int c = 0; c < 2; ++c)
        f << ' ' << (prev ? shortest(std::abs(row[2 + c] - (*prev)[c]) / r.control_period_s * kDeg) : "NaN");
      f << '\n';
      prev = std::array<double, 2>{row[2], row[3]};
    }
    if (!f) throw std::runtime_error("write error on " + p.string());
    cmd_files.push_back("data/" + std::to_string(k) + "-cmd.dat");
  }
  // The limits drawn are the first run's (the runs of one scenario share them).
  const auto& lim = runs[0].limits;
  auto runs_plot = [&](const std::vector<std::string>& files_k, int column) {
    std::ostringstream c;
    for (std::size_t k = 0; k < runs.size(); ++k)
      c << (k ? ", " : "") << "'" << files_k[k] << "' using 1:" << column << " with lines ls " << k + 1 << " title "
        << gnuplotQuote(runs[k].name) << " noenhanced";
    return c.str();
  };
  auto limit_lines = [&](bool on, std::optional<double> lo, double hi, const char* what) {
    if (!on) return std::string();
    std::string l = ", " + shortest(hi * kDeg) + " with lines ls 101 title '" + what + "'";
    if (lo) l += ", " + shortest(*lo * kDeg) + " with lines ls 101 notitle";
    return l;
  };
  gp << "# ---- constrained figure set: deflections and rates with the actuator limits ----\n";
  gp << "set style line 101 lc rgb '#555555' lw 1.5 dt 3\n";
  gp << "unset title\nset key top center horizontal box opaque font ',9' samplen 3\nset offsets 0, 0, graph 0.25, 0\n";
  gp << "set terminal " << term << " size 1000,1200 " << font << (cairo ? " enhanced" : "") << "\n";
  gp << "set output 'constrained.png'\n";
  std::string plain_title = title + " (constrained: applied deflections, travel limits)";
  std::replace(plain_title.begin(), plain_title.end(), '_', ' ');
  gp << "set multiplot layout 3,1 title " << gnuplotQuote(plain_title) << " font ',13'\n";
  gp << "set ylabel 'depth z (m)'\n";
  gp << "plot " << runs_plot(data_files, 2) << ", '" << data_files[0]
     << "' using 1:7 with lines ls 100 title 'reference' noenhanced\n";
  gp << "set ylabel 'fin deflection {/Symbol d}_f (deg)'\n";
  gp << "plot " << runs_plot(data_files, 4)
     << limit_lines(lim[0].travel_limit, lim[0].travel_min_rad, lim[0].travel_max_rad, "travel limits") << "\n";
  gp << "set ylabel 'cavitator deflection {/Symbol d}_c (deg)'\n";
  gp << "plot " << runs_plot(data_files, 5)
     << limit_lines(lim[1].travel_limit, lim[1].travel_min_rad, lim[1].travel_max_rad, "travel limits") << "\n";
  gp << "unset multiplot\nset output\n";
  gp << "set terminal " << term << " size 1000,850 " << font << (cairo ? " enhanced" : "") << "\n";
  gp << "set output 'constrained_rate.png'\n";
  plain_title = title + " (constrained: commanded rates |u(k) - u(k-1)| / T, rate limits)";
  std::replace(plain_title.begin(), plain_title.end(), '_', ' ');
  gp << "set multiplot layout 2,1 title " << gnuplotQuote(plain_title) << " font ',13'\n";
  gp << "set ylabel 'fin rate |d{/Symbol d}_f/dt| (deg/s)'\n";
  gp << "plot " << runs_plot(cmd_files, 4)
     << limit_lines(lim[0].rate_limit, std::nullopt, lim[0].rate_max_rad_s, "rate limit") << "\n";
  gp << "set ylabel 'cavitator rate |d{/Symbol d}_c/dt| (deg/s)'\n";
  gp << "plot " << runs_plot(cmd_files, 5)
     << limit_lines(lim[1].rate_limit, std::nullopt, lim[1].rate_max_rad_s, "rate limit") << "\n";
  gp << "unset multiplot\nset output\n";
  (void)opt;
  files.constrained_pngs = {(out / "constrained.png").string(), (out / "constrained_rate.png").string()};
}
}  // namespace

ReportFiles writeReport(const std::vector<RunRecording>& runs, const ReportOptions& opt) {
  if (runs.empty()) throw std::invalid_argument("writeReport: no runs");
  if (opt.t_max && !(std::isfinite(*opt.t_max) && *opt.t_max > 0))
    throw std::invalid_argument("writeReport: t_max must be a finite number > 0");
  const fs::path out(opt.out_dir);
  std::error_code ec;
  fs::create_directories(out / "data", ec);
  if (ec) throw std::runtime_error("cannot create " + (out / "data").string() + ": " + ec.message());

  // One data file per run: the truth rows with the applied deflections of the same row index
  // (both files have one row per bench tick), pitch and deflections in degrees for readability.
  std::vector<std::string> data_files;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const RunRecording& r = runs[k];
    const fs::path p = out / "data" / (std::to_string(k) + ".dat");
    std::ofstream f(p);
    if (!f) throw std::runtime_error("cannot write " + p.string());
    f << "# " << r.name << " (" << r.dir
      << ")\n# t_s z_m theta_deg delta_f_deg delta_c_deg planing_force_N z_ref_m contact\n";
    ReferenceGenerator ref(r.reference);
    constexpr double kDeg = 180.0 / M_PI;
    std::size_t a = 0;
    for (std::size_t i = 0; i < r.t.size(); ++i) {
      while (a + 1 < r.act_t.size() && r.act_t[a + 1] <= r.t[i]) ++a;
      const bool have_act = a < r.act_t.size() && r.act_t[a] <= r.t[i];
      f << shortest(r.t[i]) << ' ' << shortest(r.z[i]) << ' ' << shortest(r.theta[i] * kDeg) << ' '
        << (have_act ? shortest(r.delta_f[a] * kDeg) : "NaN") << ' '
        << (have_act ? shortest(r.delta_c[a] * kDeg) : "NaN") << ' ' << shortest(r.planing_force[i]) << ' '
        << shortest(ref.at(r.t[i])[0]) << ' ' << shortest(r.contact[i]) << '\n';
    }
    if (!f) throw std::runtime_error("write error on " + p.string());
    data_files.push_back(("data/" + std::to_string(k) + ".dat"));
  }

  std::string title = opt.title;
  if (title.empty()) {
    std::vector<std::string> names;
    for (const auto& r : runs)
      if (std::find(names.begin(), names.end(), r.scenario) == names.end()) names.push_back(r.scenario);
    for (const auto& n : names) title += (title.empty() ? "" : ", ") + n;
  }

  struct Panel {
    const char* file;  // PNG name without extension
    const char* ylabel;
    int column;      // in the data files
    bool reference;  // overlay z_r
  };
  const std::vector<Panel> panels = {
      {"depth", "depth z (m)", 2, true},
      {"pitch", "pitch angle {/Symbol q} (deg)", 3, false},
      {"fin", "fin deflection {/Symbol d}_f (deg)", 4, false},
      {"cavitator", "cavitator deflection {/Symbol d}_c (deg)", 5, false},
      {"planing_force", "planing force F_{plane} (N)", 6, false},
  };
  // Line styles: distinguishable in colour and in grey (solid, dashed, dash-dot, dotted, ...).
  const std::vector<std::string> colours = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                                            "#ff7f0e", "#17becf", "#8c564b"};
  const std::vector<int> dashes = {1, 2, 4, 3, 5, 1, 2};

  const std::string term = gnuplotPngTerminal(opt.gnuplot);
  const bool cairo = term == "pngcairo";
  std::ostringstream gp;
  gp << "# written by scvbench report; rerun with: cd " << out.string() << " && gnuplot report.gp\n";
  for (std::size_t k = 0; k < runs.size(); ++k)
    gp << "set style line " << k + 1 << " lc rgb '" << colours[k % colours.size()] << "' lw " << (cairo ? 1.6 : 2)
       << " dt " << dashes[k % dashes.size()] << "\n";
  gp << "set style line 100 lc rgb 'black' lw 1.2 dt 2\n"
        "set grid lc rgb '#dddddd'\nset xlabel 'time t (s)'\n"
        // The legend sits in head room above the data (25 % of the y range), so it hides no curve.
        "set key top center horizontal box opaque font ',9' samplen 3\nset offsets 0, 0, graph 0.25, 0\n"
        "set datafile missing 'NaN'\n";
  if (opt.t_max) gp << "set xrange [0:" << shortest(*opt.t_max) << "]\n";
  auto plotCommand = [&](const Panel& p) {
    std::ostringstream c;
    c << "plot ";
    for (std::size_t k = 0; k < runs.size(); ++k) {
      if (k) c << ", ";
      c << "'" << data_files[k] << "' using 1:" << p.column << " with lines ls " << k + 1 << " title "
        << gnuplotQuote(runs[k].name) << " noenhanced";
    }
    if (p.reference) c << ", '" << data_files[0] << "' using 1:7 with lines ls 100 title 'reference' noenhanced";
    return c.str();
  };
  ReportFiles files;
  // The overview: the paper's quantities in one picture (3 x 2 panels, the last one the table).
  const std::string font = cairo ? "font 'DejaVu Sans,10'" : "font 'DejaVuSans,9'";
  gp << "set terminal " << term << " size 1200,1100 " << font << (cairo ? " enhanced" : "") << "\n";
  gp << "set output 'overview.png'\n";
  std::string plain_title = title;  // the multiplot title is always enhanced text: no '_' subscripts
  std::replace(plain_title.begin(), plain_title.end(), '_', ' ');
  gp << "set multiplot layout 3,2 title " << gnuplotQuote(plain_title) << " font ',13'\n";
  for (const Panel& p : panels) {
    gp << "set ylabel "
       << "'" << p.ylabel << "' enhanced\n";
    gp << plotCommand(p) << "\n";
  }
  // Sixth panel: the Table-2 numbers as text.
  gp << "unset xlabel\nunset ylabel\nunset border\nunset tics\nunset grid\nunset key\nset offsets 0, 0, 0, 0\n"
        "set xrange [0:1]\nset yrange [0:1]\n";
  {
    double y = 0.92;
    gp << "set label 1 'per run: settling time (s) / overshoot (%) / peak planing force (N) /' at 0.02," << y
       << " font ',10' noenhanced\n";
    y -= 0.06;
    gp << "set label 50 '             wall contacts / RMS depth error (m)' at 0.02," << y << " font ',10' noenhanced\n";
    int label = 2;
    for (std::size_t k = 0; k < runs.size() && label < 40; ++k) {
      y -= 0.08;
      const TableRow t = tableRow(runs[k]);
      std::string text = runs[k].name + ":  " + fmtOptional(t.settling, 3, "n/a") + " / " +
                         fmtOptional(t.overshoot, 2, "n/a") + " / " + fixed(t.peak, 1) + " / " +
                         std::to_string(t.contacts) + " / " + fmtOptional(t.rms, 4, "n/a");
      std::string esc;
      for (char c : text) esc += c == '\'' ? std::string("''") : std::string(1, c);
      gp << "set label " << label++ << " '" << esc << "' at 0.02," << y << " tc rgb '" << colours[k % colours.size()]
         << "' font ',10' noenhanced\n";
    }
    gp << "plot NaN notitle\n";
    gp << "unset label\n";
  }
  gp << "unset multiplot\nset output\n";
  gp << "set border\nset tics\nset grid\nset key\nset offsets 0, 0, graph 0.25, 0\nset autoscale x\nset autoscale y\n"
        "set xlabel 'time t (s)'\n";
  if (opt.t_max) gp << "set xrange [0:" << shortest(*opt.t_max) << "]\n";
  gp << "set terminal " << term << " size 900,480 " << font << (cairo ? " enhanced" : "") << "\n";
  for (const Panel& p : panels) {
    gp << "set output '" << p.file << ".png'\n";
    gp << "set title " << gnuplotQuote(title) << " noenhanced\n";
    gp << "set ylabel '" << p.ylabel << "'\n";
    gp << plotCommand(p) << "\nset output\n";
    files.panel_pngs.push_back((out / (std::string(p.file) + ".png")).string());
  }
  if (opt.constrained) writeConstrainedFigures(runs, opt, out, title, term, font, cairo, data_files, gp, files);
  files.gnuplot_script = (out / "report.gp").string();
  {
    std::ofstream f(files.gnuplot_script);
    f << gp.str();
    if (!f) throw std::runtime_error("cannot write " + files.gnuplot_script);
  }
  files.overview_png = (out / "overview.png").string();
  files.table_md = (out / "table2.md").string();
  files.table_csv = (out / "table2.csv").string();
  {
    std::ofstream md(files.table_md);
    md << table2Markdown(runs);
    std::ofstream csv(files.table_csv);
    csv << table2Csv(runs);
    if (!md || !csv) throw std::runtime_error("cannot write the tables in " + out.string());
  }
  std::string output;
  const int rc = runCapture("cd " + shellQuote(out.string()) + " && " + shellQuote(opt.gnuplot) + " report.gp", output);
  if (rc != 0)
    throw std::runtime_error("gnuplot failed (exit " + std::to_string(rc) + ") on " + files.gnuplot_script +
                             (output.empty() ? std::string() : ":\n" + output));
  for (const std::string& png : files.panel_pngs)
    if (!fs::exists(png) || fs::file_size(png) == 0) throw std::runtime_error("gnuplot wrote no " + png);
  for (const std::string& png : files.constrained_pngs)
    if (!fs::exists(png) || fs::file_size(png) == 0) throw std::runtime_error("gnuplot wrote no " + png);
  if (!fs::exists(files.overview_png) || fs::file_size(files.overview_png) == 0)
    throw std::runtime_error("gnuplot wrote no " + files.overview_png);
  return files;
}

}  // namespace scv::hil
