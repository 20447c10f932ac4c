// scvbench sdp solve / export end to end: one JSON object with the exact keys, exit codes, a
// malformed file named with its line, an exported online SDP that reads back and solves.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "random_sdp.hpp"
#include "scv/sdp/ipm_solver.hpp"
#include "scv/sdp/sdpa_io.hpp"

namespace {

struct CliRun {
  int code;
  std::string out;
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(SCV_BIN_DIR) + "/scvbench " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  CliRun r{-1, ""};
  if (!p) return r;
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) r.out += buf;
  const int st = pclose(p);
  r.code = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

std::string tmpPath(const std::string& name) { return ::testing::TempDir() + "/" + name; }

// The random feasible SDP the solve tests use, written to `name` in the temporary directory.
std::string randomSdpFile(const std::string& name, scv::sdp::SdpProblem* problem = nullptr) {
  const scv::sdp::SdpProblem p = scv::sdp::testgen::randomFeasibleSdp(4, 9, {5, 3});
  const std::string f = tmpPath(name);
  scv::sdp::writeSdpaFile(f, p);
  if (problem) *problem = p;
  return f;
}

}  // namespace

TEST(SdpCli, SolvePrintsOneJsonObjectWithTheContractKeys) {
  scv::sdp::SdpProblem p;
  const std::string f = randomSdpFile("cli_random.dat-s", &p);
  const CliRun r = run("sdp solve " + f);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* key : {"\"status\": \"optimal\"",
                          "\"primal_objective\": ", "\"dual_objective\": ", "\"iterations\": ", "\"solve_time_ms\": "})
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " in " << r.out;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one line: " << r.out;
  // the printed objective is the library's
  const double expect = scv::sdp::IpmSolver().solve(p).primal_objective;
  const size_t k = r.out.find("\"primal_objective\": ") + 20;
  EXPECT_NEAR(std::stod(r.out.substr(k)), expect, 1e-9 * (1 + std::fabs(expect)));
}

// The JSON's value of key (a number) in out.
double jsonValue(const std::string& out, const std::string& key, size_t from = 0) {
  const size_t k = out.find("\"" + key + "\": ", from);
  if (k == std::string::npos) return NAN;
  return std::stod(out.substr(k + key.size() + 4));
}

// The unmet_tolerances entry `name` of a solve's JSON: present, its value the result's printed
// measure (relative_gap for "gap") and at least its tolerance, which is `tolerance`.
void expectUnmet(const std::string& out, const std::string& name, double tolerance) {
  const size_t at = out.find("{\"name\": \"" + name + "\", ");
  ASSERT_NE(at, std::string::npos) << name << " in " << out;
  const double value = jsonValue(out, "value", at);
  EXPECT_EQ(value, jsonValue(out, name == "gap" ? "relative_gap" : name)) << out;
  EXPECT_EQ(jsonValue(out, "tolerance", at), tolerance) << out;
  EXPECT_GE(value, tolerance) << out;
}

// unmet_tolerances names the tolerances the returned point misses, with the values printed for
// the result: none when optimal, the gap when stopped early, the dual residual for the online
// SDP at 1e-9 (near_optimal: its dual residual stalls above 1e-9 once the gap is below it).
TEST(SdpCli, SolveReportsTheTolerancesTheResultMisses) {
  const std::string f = randomSdpFile("cli_random_unmet.dat-s");
  const CliRun ok = run("sdp solve " + f);
  ASSERT_EQ(ok.code, 0) << ok.out;
  EXPECT_NE(ok.out.find("\"unmet_tolerances\": []}"), std::string::npos) << ok.out;
  const CliRun early = run("sdp solve " + f + " --max-iter 2");
  EXPECT_EQ(early.code, 1) << early.out;
  EXPECT_NE(early.out.find("\"status\": \"max_iter\""), std::string::npos) << early.out;
  expectUnmet(early.out, "gap", 1e-9);
}

// Option values out of range are bad input, before anything is solved.
TEST(SdpCli, OptionsOutOfRangeExitTwo) {
  const std::string f = randomSdpFile("cli_random_options.dat-s");
  const CliRun huge = run("sdp solve " + f + " --max-iter 99999999999999");
  EXPECT_EQ(huge.code, 2) << huge.out;
  EXPECT_NE(huge.out.find("--max-iter must be an integer in 1..2147483647"), std::string::npos) << huge.out;
  EXPECT_EQ(run("sdp solve " + f + " --max-iter 2.5").code, 2);
  const CliRun negative = run("sdp solve " + f + " --time-budget-ms -5");
  EXPECT_EQ(negative.code, 2) << negative.out;
  EXPECT_NE(negative.out.find("--time-budget-ms must be >= 0"), std::string::npos) << negative.out;
}

TEST(SdpCli, MalformedFileExitsTwoNamingTheLine) {
  const std::string f = tmpPath("cli_bad.dat-s");
  std::ofstream(f) << "1\n1\n2\n1.0\n1 1 1 1 1.0\n1 1 1 2 oops\n";
  const CliRun r = run("sdp solve " + f);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.out.find(f + ":6:"), std::string::npos) << r.out;
  EXPECT_EQ(run("sdp solve /nonexistent.dat-s").code, 2);
  EXPECT_EQ(run("sdp frobnicate").code, 2);
}

// A file as SDPA's manual writes it (example 1: annotated header, braces) is solved, to the
// manual's optimum -41.9 (SDPA's objValPrimal) and to the library's objective on the plain file.
TEST(SdpCli, SolvesAFileWithTheSdpaManualsAnnotatedHeader) {
  const std::string f = tmpPath("cli_sdpa_manual.dat-s");
  const std::string entries = "0 1 1 1 -11\n0 1 2 2 23\n1 1 1 1 10\n1 1 1 2 4\n2 1 2 2 -8\n3 1 1 2 -8\n3 1 2 2 -2\n";
  std::ofstream(f) << "\"Example 1: mDim = 3, nBLOCK = 1, {2}\"\n   3  =  mDIM\n   1  =  nBOLCK\n"
                   << "   2  = bLOCKsTRUCT\n{48, -8, 20}\n"
                   << entries;
  const CliRun r = run("sdp solve " + f);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("\"status\": \"optimal\""), std::string::npos) << r.out;
  const size_t k = r.out.find("\"primal_objective\": ") + 20;
  EXPECT_NEAR(std::stod(r.out.substr(k)), -41.9, 1e-7 * 41.9);
  std::istringstream plain("3\n1\n2\n48 -8 20\n" + entries);
  const double expect = scv::sdp::IpmSolver().solve(scv::sdp::readSdpa(plain)).primal_objective;
  EXPECT_EQ(std::stod(r.out.substr(k)), expect);  // %.17g: the same double
}

TEST(SdpCli, ExportWritesTheOnlineSdpOfAStep) {
  const std::string f = tmpPath("cli_step2.dat-s");
  const CliRun r = run("sdp export " + std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml --step 2 --out " + f +
                       " --set mpc.controller=lmi-fcv --set mpc.horizon=3 --set mpc.lmi.time_budget_ms=0");
  ASSERT_EQ(r.code, 0) << r.out;
  const scv::sdp::SdpProblem p = scv::sdp::readSdpaFile(f);
  EXPECT_EQ(p.numBlocks(), 12);
  EXPECT_EQ(p.numVariables(), 33);
  const CliRun s = run("sdp solve " + f + " --tolerance 1e-7");
  EXPECT_EQ(s.code, 0) << s.out;
  // at 1e-9 the dual residual stalls above the tolerance: near_optimal, and the JSON says why
  const CliRun tight = run("sdp solve " + f);
  EXPECT_EQ(tight.code, 0) << tight.out;
  EXPECT_NE(tight.out.find("\"status\": \"near_optimal\""), std::string::npos) << tight.out;
  expectUnmet(tight.out, "dual_infeasibility", 1e-9);
  // the header's LMI count is the file's block count: 12 for lmi-fcv, the paper's 5 plus the
  // tie-break block for lmi-ordinary (docs/controller.md choice 16)
  auto header = [](const std::string& path) {
    std::ifstream in(path);
    std::string all, line;
    while (std::getline(in, line) && !line.empty() && line[0] == '"') all += line + "\n";
    return all;
  };
  EXPECT_NE(header(f).find(", 12 LMIs\n"), std::string::npos) << header(f);
  const std::string g = tmpPath("cli_step2_ordinary.dat-s");
  ASSERT_EQ(run("sdp export " + std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml --step 2 --out " + g +
                " --set mpc.controller=lmi-ordinary --set mpc.lmi.time_budget_ms=0")
                .code,
            0);
  EXPECT_EQ(scv::sdp::readSdpaFile(g).numBlocks(), 6);
  EXPECT_NE(header(g).find(", 6 LMIs (the paper's 5 and the min-norm tie-break block"), std::string::npos) << header(g);
  // baseline solves no SDP; a step beyond the run is bad input
  EXPECT_EQ(run("sdp export " + std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml --step 2 --out " + f).code, 2);
  EXPECT_EQ(run("sdp export " + std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml --step 100000 --out " + f +
                " --set mpc.controller=lmi-ordinary --set mpc.lmi.time_budget_ms=0 --set duration_s=0.02")
                .code,
            2);
}
