// `scvbench simulate` end to end (the binary in build/bin).
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>
#include <cstdlib>
#include <sstream>

#include "../common/test_util.hpp"
#include "scv/common/csv.hpp"
#include "scv/model/lpv.hpp"

namespace {
struct CliRun {
  int code;
  std::string err;
};
CliRun simulate(const std::string& args) {
  const std::string errFile =
      (std::filesystem::temp_directory_path() / ("scv_model_cli_stderr_" + std::to_string(::getpid()) + ".txt"))
          .string();
  const std::string cmd = std::string(SCV_BIN_DIR) + "/scvbench simulate " + args + " 2>" + errFile;
  const int st = std::system(cmd.c_str());
  return CliRun{WIFEXITED(st) ? WEXITSTATUS(st) : -1, scv::test::readFile(errFile)};
}
std::string trimmedInput() {
  // Trim, then a 10 ms fin pulse of +0.02 rad at 0.1 s.
  const auto u = scv::model::trimInput(scv::model::buildLpvModel(scv::model::VehicleParams{}));
  const auto f = [](double v) { return scv::common::formatNumber(v); };
  std::ostringstream os;
  os << "t,delta_f,delta_c\n0," << f(u(0)) << "," << f(u(1)) << "\n0.1," << f(u(0) + 0.02) << "," << f(u(1))
     << "\n0.11," << f(u(0)) << "," << f(u(1)) << "\n";
  return os.str();
}
}  // namespace

TEST(SimulateCli, WritesOneRowPerStepFromTimeZeroAndIsDeterministic) {
  const auto dir = scv::test::scratchDir();
  const auto u = scv::test::writeFile(dir / "u.csv", trimmedInput());
  const auto x1 = (dir / "x1.csv").string(), x2 = (dir / "x2.csv").string();
  ASSERT_EQ(simulate("--input " + u + " --duration 0.3 --out " + x1).code, 0);
  ASSERT_EQ(simulate("--input " + u + " --duration 0.3 --out " + x2).code, 0);
  EXPECT_EQ(scv::test::readFile(x1), scv::test::readFile(x2));  // byte-identical rerun
  const auto t = scv::common::readCsv(x1, {"t", "z", "w", "theta", "q", "F_plane_N", "contact"});
  EXPECT_EQ(t.header, (std::vector<std::string>{"t", "z", "w", "theta", "q", "F_plane_N", "contact"}));
  ASSERT_EQ(t.rows.size(), 601u);  // t = 0, 0.0005, ..., 0.3
  EXPECT_EQ(t.rows[0], (std::vector<double>{0, 0, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(t.rows.back()[0], 0.3, 1e-12);
  // Trim held before 0.1 s; the 10 ms fin pulse then moves the vehicle.
  EXPECT_LT(std::abs(t.rows[200][1]), 1e-9);
  EXPECT_GT(std::abs(t.rows.back()[1]), 1e-4);
  for (const auto& r : t.rows) EXPECT_TRUE(r[6] == 0 || r[6] == 1 || r[6] == -1);
  // --dt changes the number of rows.
  const auto x3 = (dir / "x3.csv").string();
  ASSERT_EQ(simulate("--input " + u + " --duration 0.3 --dt 0.001 --out " + x3).code, 0);
  EXPECT_EQ(scv::common::readCsv(x3).rows.size(), 301u);
}

TEST(SimulateCli, MalformedInputIsExitTwoNamingTheLine) {
  const auto dir = scv::test::scratchDir();
  struct Case {
    std::string text, needle;
  };
  const std::vector<Case> cases = {
      {"t,delta_f\n0,0.1\n", ":1: missing column 'delta_c'"},
      {"t,delta_f,delta_c\n0,0.1,0\n0.1,nan,0\n", ":3: column 'delta_f': non-finite value 'nan'"},
      {"t,delta_f,delta_c\n0,0.1,0\n0.2,0.1,0\n0.1,0.1,0\n", ":4: time not increasing"},
      {"t,delta_f,delta_c\n0,0.1,0\n0.1,0.1,0\n0.1,0.1,0\n", ":4: time not increasing"},
      {"t,delta_f,delta_c\n0,0.1,x\n", ":2: column 'delta_c': 'x' is not a number"},
      {"t,delta_f,delta_c\n0.5,0.1,0\n", ":2: the first row must be at t <= 0"},
  };
  const char* names[] = {"u0.csv", "u1.csv", "u2.csv", "u3.csv", "u4.csv", "u5.csv"};
  int i = 0;
  for (const auto& c : cases) {
    const auto u = scv::test::writeFile(dir / names[i++], c.text);
    const CliRun r = simulate("--input " + u + " --duration 0.1 --out " + (dir / "x.csv").string());
    EXPECT_EQ(r.code, 2) << c.text;
    EXPECT_NE(r.err.find(u + c.needle), std::string::npos) << r.err;
  }
  const CliRun missing = simulate("--input " + (dir / "none.csv").string() + " --duration 0.1 --out x.csv");
  EXPECT_EQ(missing.code, 2);
}

TEST(SimulateCli, BadConfigAndArgumentsAreExitTwo) {
  const auto dir = scv::test::scratchDir();
  const auto u = scv::test::writeFile(dir / "u.csv", trimmedInput());
  const std::string out = " --out " + (dir / "x.csv").string();
  CliRun r = simulate("--input " + u + " --duration 0.1" + out + " --set vehicle.sigma=2");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("key 'vehicle.sigma'"), std::string::npos) << r.err;
  const auto cfg = scv::test::writeFile(dir / "v.yaml", "vehicle:\n  V: 75\n  colour: red\n");
  r = simulate("--input " + u + " --duration 0.1" + out + " --config " + cfg);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find(cfg + ":3: key 'vehicle.colour': unknown key"), std::string::npos) << r.err;
  EXPECT_EQ(simulate("--input " + u + out).code, 2);  // no duration
  EXPECT_EQ(simulate("--input " + u + " --duration -1" + out).code, 2);
  EXPECT_EQ(simulate("--input " + u + " --duration 0.1 --dt 0.1" + out).code, 2);  // dt > tau
  EXPECT_EQ(simulate("--input " + u + " --duration 0.1 --bogus 1" + out).code, 2);
  EXPECT_EQ(simulate("--help").code, 0);
}
