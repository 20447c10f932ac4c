// scvbench report's library part (scv/hil/report.hpp): reading recorded run directories, the
// Table-2 numbers, the gnuplot figures and the bad-input errors.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "scv/hil/closed_loop_run.hpp"
#include "scv/hil/report.hpp"
#include "scv/hil/scenario.hpp"

namespace fs = std::filesystem;
using scv::hil::ReportInputError;

namespace {

fs::path scratch() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  // Per process too: several build trees may run this suite at the same time on one machine.
  const fs::path d = fs::temp_directory_path() / "scv_report_tests" / std::to_string(::getpid()) /
                     (std::string(info->test_suite_name()) + "." + info->name());
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

void write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }
std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

std::string num(double v) {
  std::ostringstream o;
  o.precision(17);
  o << v;
  return o.str();
}

// A synthetic recording of a 1 m step: z(t) a damped oscillation around 1 with a known overshoot,
// a planing force pulse with a known peak, and contact intervals. The controller runs every
// `decimation`-th tick (computed = 1), as with sensor_decimation > 1.
struct Synthetic {
  double T = 0.004;
  int ticks = 120;
  int decimation = 2;
  double zeta_omega = 18.0, omega = 40.0;  // z = 1 - e^{-a t} cos(w t)
  double force_scale = 500.0;
  std::vector<double> t, z, force;
  std::vector<int> contact;
};

Synthetic makeRun(const fs::path& dir, double a, double w, double force_scale, const std::string& source_text) {
  Synthetic s;
  s.zeta_omega = a;
  s.omega = w;
  s.force_scale = force_scale;
  fs::create_directories(dir);
  write(dir / "scenario.resolved.yaml",
        "# Fully resolved scenario (synthetic)\nname: synthetic\nmode: lockstep\nreference:\n  type: step\n"
        "  offset_m: 0\n  start_s: 0\n  amplitude_m: 1\nmpc:\n  controller: lmi-fcv\n  horizon: 3\n");
  std::string truth = "t_s,tick,seq,source,z_m,w_mps,theta_rad,q_radps,planing_force_N,contact,h_prime,pi1,pi3\n";
  std::string act =
      "t_s,tick,seq,source,delta_f_rad,delta_c_rad,fin_travel_sat,cav_travel_sat,fin_rate_sat,cav_rate_sat\n";
  std::string cmd =
      "t_s,tick,seq,source,step,computed,delta_f_rad,delta_c_rad,z_ref_m,status,iterations,cost_bound,deadline_"
      "missed\n";
  for (int k = 0; k < s.ticks; ++k) {
    const double t = k * s.T;
    const double z = 1.0 - std::exp(-a * t) * std::cos(w * t);
    // Force: sign-alternating pulses; contact while |force| > 0.3 * scale (several separate intervals).
    const double f = force_scale * std::sin(3.0 * w * t) * std::exp(-0.5 * a * t);
    const int c = std::abs(f) > 0.3 * force_scale ? (f > 0 ? 1 : -1) : 0;
    s.t.push_back(t);
    s.z.push_back(z);
    s.force.push_back(f);
    s.contact.push_back(c);
    truth += num(t) + "," + std::to_string(k) + "," + std::to_string(k) + "," + source_text + "," + num(z) + ",0.1," +
             num(0.01 * std::sin(w * t)) + ",0," + num(f) + "," + std::to_string(c) + ",0,0,0\n";
    act += num(t) + "," + std::to_string(k) + "," + std::to_string(k) + ",actuator-gateway," +
           num(0.1 * std::cos(w * t)) + "," + num(-0.03 + 0.01 * t) + ",0,0,0,0\n";
    const bool computed = k % s.decimation == 0;
    cmd += num(t) + "," + std::to_string(k) + "," + std::to_string(k) + ",mpc," + std::to_string(k / s.decimation) +
           "," + (computed ? "1" : "0") + ",0.1,-0.03,1," + (k == 20 || k == 40 ? "1" : "0") + ",7,0.5,0\n";
  }
  write(dir / "plant_truth.csv", truth);
  write(dir / "actuator_state.csv", act);
  write(dir / "control_command.csv", cmd);
  return s;
}

// The Table-2 quantities computed directly from their definitions (docs/hil.md), on the computed
// control steps only: an independent implementation of what RunMetrics does.
struct Expected {
  std::optional<double> settling;
  double overshoot = 0.0, peak = 0.0;
  long contacts = 0;
};
Expected expectedOf(const Synthetic& s) {
  Expected e;
  std::vector<int> idx;
  for (int k = 0; k < s.ticks; k += s.decimation) idx.push_back(k);
  // settling: the earliest computed step from which every later computed step is in the 2 % band.
  for (std::size_t j = 0; j < idx.size(); ++j) {
    bool inside = true;
    for (std::size_t l = j; l < idx.size(); ++l) inside = inside && std::abs(s.z[idx[l]] - 1.0) <= 0.02;
    if (inside) {
      e.settling = s.t[idx[j]];
      break;
    }
  }
  bool prev = false;
  for (int k : idx) {
    e.overshoot = std::max(e.overshoot, 100.0 * (s.z[k] - 1.0));
    e.peak = std::max(e.peak, std::abs(s.force[k]));
    const bool c = s.contact[k] != 0;
    if (c && !prev) ++e.contacts;
    prev = c;
  }
  return e;
}

std::vector<std::string> splitLine(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) out.push_back(cell);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

bool isPng(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char sig[8] = {};
  f.read(sig, 8);
  const unsigned char expected[8] = {0x89, 'P', 'N', 'G', 0x0D, 0x0A, 0x1A, 0x0A};
  return f.gcount() == 8 && std::memcmp(sig, expected, 8) == 0;
}

}  // namespace

TEST(Report, TwoSyntheticRunsGiveFiguresAndATableMatchingIndependentMetrics) {
  const fs::path d = scratch();
  // Run "fast" settles inside the record, "slow" (light damping) does not: settling is n/a.
  const Synthetic fast = makeRun(d / "fast", 18.0, 40.0, 500.0, "plant");
  const Synthetic slow = makeRun(d / "slow", 2.0, 25.0, 1234.5, "\"plant, quoted\"");
  const Expected ef = expectedOf(fast), es = expectedOf(slow);
  ASSERT_TRUE(ef.settling.has_value());
  ASSERT_FALSE(es.settling.has_value());
  ASSERT_GT(ef.overshoot, 1.0);  // the cases exercise non-trivial values
  ASSERT_GE(ef.contacts, 2);

  std::vector<scv::hil::RunRecording> runs = {scv::hil::loadRunRecording((d / "fast").string()),
                                              scv::hil::loadRunRecording((d / "slow").string(), "slow run")};
  EXPECT_EQ(runs[0].name, "fast");
  EXPECT_EQ(runs[1].name, "slow run");
  EXPECT_EQ(runs[0].t.size(), 120u);
  EXPECT_EQ(runs[0].summary.control_steps, 60);

  scv::hil::ReportOptions opt;
  opt.out_dir = (d / "out").string();
  const scv::hil::ReportFiles files = scv::hil::writeReport(runs, opt);
  ASSERT_EQ(files.panel_pngs.size(), 5u);
  for (const std::string& png : files.panel_pngs) {
    EXPECT_TRUE(isPng(png)) << png;
    EXPECT_GT(fs::file_size(png), 2000u) << png;  // a plot, not an empty canvas header
  }
  EXPECT_TRUE(isPng(files.overview_png));
  EXPECT_GT(fs::file_size(files.overview_png), 10000u);

  // table2.csv: full precision, compared with the independent computation.
  std::ifstream csv(files.table_csv);
  std::string header, row_fast, row_slow;
  std::getline(csv, header);
  std::getline(csv, row_fast);
  std::getline(csv, row_slow);
  EXPECT_EQ(header,
            "run,scenario,controller,N,settling_time_s,overshoot_pct,peak_planing_force_N,wall_contacts,rms_depth_"
            "error_m,fallback_steps");
  const auto f = splitLine(row_fast), s = splitLine(row_slow);
  ASSERT_EQ(f.size(), 10u) << row_fast;
  ASSERT_EQ(s.size(), 10u) << row_slow;
  EXPECT_EQ(f[0], "fast");
  EXPECT_EQ(f[2], "lmi-fcv");
  EXPECT_EQ(f[3], "3");
  // Same formula on the same doubles: equal to round-off (the values are O(1..1e3)).
  EXPECT_NEAR(std::stod(f[4]), *ef.settling, 1e-12);
  EXPECT_NEAR(std::stod(f[5]), ef.overshoot, 1e-9);
  EXPECT_NEAR(std::stod(f[6]), ef.peak, 1e-9);
  EXPECT_EQ(std::stol(f[7]), ef.contacts);
  EXPECT_EQ(f[9], "2");  // the two synthetic fallback steps
  EXPECT_EQ(s[0], "slow run");
  EXPECT_EQ(s[4], "");  // not settled: empty cell
  EXPECT_NEAR(std::stod(s[5]), es.overshoot, 1e-9);
  EXPECT_NEAR(std::stod(s[6]), es.peak, 1e-9);
  EXPECT_EQ(std::stol(s[7]), es.contacts);
  EXPECT_EQ(s[9], "2");

  // table2.md: the same numbers, rounded for reading.
  std::ifstream md(files.table_md);
  const std::string text((std::istreambuf_iterator<char>(md)), {});
  char buf[64];
  std::snprintf(buf, sizeof buf, "| %.3f | %.2f | %.1f | %ld |", *ef.settling, ef.overshoot, ef.peak, ef.contacts);
  EXPECT_NE(text.find(buf), std::string::npos) << buf << "\n" << text;
  std::snprintf(buf, sizeof buf, "| n/a | %.2f | %.1f | %ld |", es.overshoot, es.peak, es.contacts);
  EXPECT_NE(text.find(buf), std::string::npos) << buf << "\n" << text;
}

// The report recomputes the metrics from the CSVs; on a real recorded run they must equal what the
// run itself put in summary.json (same pairing, same RunMetrics).
TEST(Report, RecomputedMetricsEqualTheClosedLoopRunsSummary) {
  const fs::path d = scratch();
  const scv::hil::Scenario sc = scv::hil::loadScenario(std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml",
                                                       {"duration_s=0.6", "sensor_decimation=2"});
  const scv::hil::ClosedLoopResult res = scv::hil::runClosedLoop(sc, (d / "run").string());
  ASSERT_TRUE(res.completed) << res.error;
  const scv::hil::RunRecording r = scv::hil::loadRunRecording((d / "run").string());
  EXPECT_EQ(r.controller, "baseline");
  EXPECT_EQ(r.scenario, "step");
  EXPECT_EQ(r.summary.control_steps, res.summary.control_steps);
  EXPECT_EQ(r.summary.settling_time_s, res.summary.settling_time_s);
  EXPECT_EQ(r.summary.overshoot_pct, res.summary.overshoot_pct);
  EXPECT_EQ(r.summary.peak_planing_force_N, res.summary.peak_planing_force_N);
  EXPECT_EQ(r.summary.wall_contacts, res.summary.wall_contacts);
  EXPECT_EQ(r.summary.rms_depth_error_m, res.summary.rms_depth_error_m);
  EXPECT_EQ(r.summary.status_counts, res.summary.status_counts);
}

TEST(Report, BadInputNamesTheFileAndLine) {
  const fs::path d = scratch();
  auto expectError = [](const std::string& dir, const std::string& file_suffix, int line, const std::string& part) {
    try {
      (void)scv::hil::loadRunRecording(dir);
      ADD_FAILURE() << "accepted " << dir;
    } catch (const ReportInputError& e) {
      EXPECT_TRUE(e.file.size() >= file_suffix.size() &&
                  e.file.compare(e.file.size() - file_suffix.size(), file_suffix.size(), file_suffix) == 0)
          << e.what();
      EXPECT_EQ(e.line, line) << e.what();
      EXPECT_NE(e.reason.find(part), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(e.file + ":" + std::to_string(line) + ":"), std::string::npos);
    }
  };
  expectError((d / "nope").string(), "nope", 0, "missing run directory");

  auto fresh = [&](const std::string& name) {
    const fs::path r = d / name;
    makeRun(r, 18.0, 40.0, 500.0, "plant");
    return r;
  };
  {
    const fs::path r = fresh("no-truth");
    fs::remove(r / "plant_truth.csv");
    expectError(r.string(), "plant_truth.csv", 0, "missing file");
  }
  {
    const fs::path r = fresh("no-yaml");
    fs::remove(r / "scenario.resolved.yaml");
    expectError(r.string(), "scenario.resolved.yaml", 0, "missing file");
  }
  auto replaceLine = [](const fs::path& p, int line, const std::string& text) {
    std::ifstream in(p);
    std::string all, l;
    int n = 0;
    while (std::getline(in, l)) all += (++n == line ? text : l) + "\n";
    write(p, all);
  };
  {
    const fs::path r = fresh("short-row");
    replaceLine(r / "plant_truth.csv", 4, "0.008,2,2,plant,0.1");
    expectError(r.string(), "plant_truth.csv", 4, "expected 13 cells, found 5");
  }
  {
    const fs::path r = fresh("not-a-number");
    replaceLine(r / "actuator_state.csv", 3, "0.004,1,1,actuator-gateway,abc,0,0,0,0,0");
    expectError(r.string(), "actuator_state.csv", 3, "column 'delta_f_rad': not a number 'abc'");
  }
  {
    const fs::path r = fresh("nan");
    replaceLine(r / "plant_truth.csv", 5, "0.012,3,3,plant,nan,0,0,0,0,0,0,0,0");
    expectError(r.string(), "plant_truth.csv", 5, "non-finite");
  }
  {
    const fs::path r = fresh("missing-column");
    replaceLine(r / "control_command.csv", 1,
                "t_s,tick,seq,source,step,computed,delta_f_rad,delta_c_rad,z_ref_m,STATUS,iterations,cost_bound,"
                "deadline_missed");
    expectError(r.string(), "control_command.csv", 1, "missing column 'status'");
  }
  {
    const fs::path r = fresh("bad-status");
    replaceLine(r / "control_command.csv", 2, "0,0,0,mpc,0,1,0.1,-0.03,1,9,7,0.5,0");
    expectError(r.string(), "control_command.csv", 2, "unknown controller status");
  }
  {
    const fs::path r = fresh("bad-yaml");
    write(r / "scenario.resolved.yaml", "name: x\nreference:\n  type: step\n  amplitude_m: [1\n");
    // yaml-cpp reports an unterminated flow sequence where the input ends (line 5).
    expectError(r.string(), "scenario.resolved.yaml", 5, "malformed YAML");
  }
  {
    const fs::path r = fresh("bad-reference");
    write(r / "scenario.resolved.yaml", "name: x\nreference:\n  type: ramp\n");
    expectError(r.string(), "scenario.resolved.yaml", 3, "reference.type");
  }
  EXPECT_THROW(scv::hil::writeReport({}, scv::hil::ReportOptions{}), std::invalid_argument);
}

TEST(Report, GnuplotFailureIsReported) {
  const fs::path d = scratch();
  makeRun(d / "a", 18.0, 40.0, 500.0, "plant");
  scv::hil::ReportOptions opt;
  opt.out_dir = (d / "out").string();
  opt.gnuplot = "false";  // a program that exists and fails
  EXPECT_THROW(scv::hil::writeReport({scv::hil::loadRunRecording((d / "a").string())}, opt), std::runtime_error);
}

// The constrained figure set: two more PNGs and the commands' data, with the scenario's travel and
// rate limits drawn (0.5 rad = 28.6479 deg, 10 rad/s = 572.958 deg/s); every other file is the same
// as in a report without it (the figures byte for byte).
TEST(Report, ConstrainedFigureSetIsAddedWithoutChangingTheOthers) {
  const fs::path d = scratch();
  const std::string hil = std::string(SCV_CONFIG_DIR) + "/scenarios/hil-step.yaml";
  std::vector<scv::hil::RunRecording> runs;
  for (const char* sat : {"on", "off"}) {
    const auto sc = scv::hil::loadScenario(hil, {"duration_s=0.5", std::string("mpc.baseline.saturation=") + sat});
    const fs::path dir = d / (std::string("baseline-") + sat);
    ASSERT_TRUE(scv::hil::runClosedLoop(sc, dir.string()).completed);
    runs.push_back(scv::hil::loadRunRecording(dir.string()));
  }
  EXPECT_TRUE(runs[0].limits[0].travel_limit && runs[0].limits[1].rate_limit);
  EXPECT_EQ(runs[0].limits[1].travel_max_rad, 0.5);
  EXPECT_EQ(runs[0].limits[0].rate_max_rad_s, 10.0);
  EXPECT_EQ(runs[0].control_period_s, 0.008);
  scv::hil::ReportOptions plain;
  plain.out_dir = (d / "plain").string();
  const auto a = scv::hil::writeReport(runs, plain);
  scv::hil::ReportOptions con = plain;
  con.out_dir = (d / "constrained").string();
  con.constrained = true;
  const auto b = scv::hil::writeReport(runs, con);
  EXPECT_TRUE(a.constrained_pngs.empty());
  ASSERT_EQ(b.constrained_pngs.size(), 2u);
  for (const auto& png : b.constrained_pngs) EXPECT_GT(fs::file_size(png), 1000u) << png;
  for (const char* f : {"overview.png", "depth.png", "pitch.png", "fin.png", "cavitator.png", "planing_force.png",
                        "table2.md", "table2.csv", "data/0.dat", "data/1.dat"})
    EXPECT_EQ(readAll(d / "plain" / f), readAll(d / "constrained" / f)) << f;
  const std::string gp = readAll(d / "constrained" / "report.gp");
  EXPECT_NE(gp.find("28.64788975654116 with lines ls 101 title 'travel limits'"), std::string::npos);
  EXPECT_NE(gp.find("-28.64788975654116 with lines ls 101 notitle"), std::string::npos);
  EXPECT_NE(gp.find("572.9577951308232 with lines ls 101 title 'rate limit'"), std::string::npos);
  // the commands' rates: the saturation-aware run never exceeds 10 rad/s, the old law does
  for (int k = 0; k < 2; ++k) {
    std::ifstream f(d / "constrained" / "data" / (std::to_string(k) + "-cmd.dat"));
    double max_rate = 0.0;
    for (std::string line; std::getline(f, line);) {
      if (line.empty() || line[0] == '#') continue;
      std::istringstream is(line);
      std::string t, uf, uc, rf, rc;
      is >> t >> uf >> uc >> rf >> rc;
      if (rf != "NaN") max_rate = std::max({max_rate, std::stod(rf), std::stod(rc)});
    }
    if (k == 0)
      EXPECT_LE(max_rate, 572.9577951308232 * (1 + 1e-9));
    else
      EXPECT_GT(max_rate, 1000.0);
  }
}
