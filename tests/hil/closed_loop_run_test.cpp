#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "scv/common/config.hpp"
#include "scv/common/csv.hpp"
#include "scv/hil/closed_loop_run.hpp"
#include "scv/hil/scenario.hpp"

namespace fs = std::filesystem;

namespace {
std::string scenarioPath(const std::string& name) { return std::string(SCV_CONFIG_DIR) + "/scenarios/" + name; }
fs::path tempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("scv_closed_loop_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  return d;
}
std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
// The recording has a text column (source), so it is split here rather than with readCsv.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::size_t col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return i;
    throw std::out_of_range("no column " + name);
  }
};
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream ss(line);
  std::string c;
  while (std::getline(ss, c, ',')) cells.push_back(c);
  return cells;
}
Table readTable(const fs::path& p) {
  std::ifstream in(p);
  Table t;
  std::string line;
  std::getline(in, line);
  t.header = split(line);
  while (std::getline(in, line)) {
    t.rows.push_back(split(line));
    EXPECT_EQ(t.rows.back().size(), t.header.size()) << p << ": " << line;
  }
  return t;
}
const char* kDeterministicFiles[] = {"plant_truth.csv", "sensor_sample.csv", "control_command.csv",
                                     "actuator_state.csv", "scenario.resolved.yaml"};
}  // namespace

TEST(ClosedLoopRun, RecordingsAreByteIdenticalAcrossRuns) {
  const auto s = scv::hil::loadScenario(scenarioPath("step.yaml"), {"sensors.z.noise_std=0.001"});
  const fs::path a = tempDir("a"), b = tempDir("b");
  const auto ra = scv::hil::runClosedLoop(s, a.string());
  const auto rb = scv::hil::runClosedLoop(s, b.string());
  ASSERT_TRUE(ra.completed) << ra.error;
  ASSERT_TRUE(rb.completed) << rb.error;
  for (const char* f : kDeterministicFiles) {
    const std::string fa = slurp(a / f);
    ASSERT_FALSE(fa.empty()) << f;
    EXPECT_EQ(fa, slurp(b / f)) << f;
  }
  EXPECT_EQ(ra.summary.settling_time_s, rb.summary.settling_time_s);
}

TEST(ClosedLoopRun, FilesHaveOneRowPerTickAndTheSummaryFields) {
  const auto s = scv::hil::loadScenario(scenarioPath("step.yaml"));
  const fs::path d = tempDir("step");
  const auto r = scv::hil::runClosedLoop(s, d.string());
  ASSERT_TRUE(r.completed);
  const Table truth = readTable(d / "plant_truth.csv");
  ASSERT_EQ(truth.rows.size(), 125u);
  EXPECT_EQ(truth.header[0], "t_s");
  EXPECT_EQ(truth.rows[124][truth.col("tick")], "124");
  EXPECT_EQ(truth.rows[124][truth.col("source")], "plant");
  EXPECT_NEAR(std::stod(truth.rows[124][truth.col("z_m")]), 1.0, 0.02);  // settled in the 2 % band
  const Table cmd = readTable(d / "control_command.csv");
  ASSERT_EQ(cmd.rows.size(), 125u);
  EXPECT_EQ(cmd.rows[0][cmd.col("status")], "5");  // not_ready during the first d steps
  EXPECT_EQ(cmd.rows[3][cmd.col("status")], "0");
  EXPECT_EQ(readTable(d / "sensor_sample.csv").rows.size(), 125u);
  EXPECT_EQ(readTable(d / "actuator_state.csv").rows.size(), 125u);
  EXPECT_EQ(scv::common::readCsv((d / "timing.csv").string(), {"solve_time_ms"}).rows.size(), 125u);
  const std::string json = slurp(d / "summary.json");
  for (const char* k : {"\"settling_time_s\": ", "\"overshoot_pct\"", "\"peak_planing_force_N\"", "\"wall_contacts\"",
                        "\"rms_depth_error_m\"", "\"control_steps\": 125", "\"deadline_misses\": 0", "\"p50\"",
                        "\"p99\"", "\"max\"", "\"completed\": true", "\"mode\": \"inprocess\"", "\"config\""})
    EXPECT_NE(json.find(k), std::string::npos) << k;
  EXPECT_EQ(json.find("\"settling_time_s\": null"), std::string::npos);
}

TEST(ClosedLoopRun, BadControllerConfigFailsBeforeWriting) {
  auto s = scv::hil::loadScenario(scenarioPath("step.yaml"));
  s.mpc["baseline"] = YAML::Load("{design_vertex: 42}");  // passes the loader's shape check only at run time
  const fs::path d = tempDir("bad");
  EXPECT_THROW(scv::hil::runClosedLoop(s, d.string()), std::invalid_argument);
  EXPECT_FALSE(fs::exists(d));
}
