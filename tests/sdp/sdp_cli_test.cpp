// scvbench sdp solve / export end to end: one JSON object with the exact keys, exit codes, a
// malformed file named with its line, an exported online SDP that reads back and solves.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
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

}  // namespace

TEST(SdpCli, SolvePrintsOneJsonObjectWithTheContractKeys) {
  const scv::sdp::SdpProblem p = scv::sdp::testgen::randomFeasibleSdp(4, 9, {5, 3});
  const std::string f = tmpPath("cli_random.dat-s");
  scv::sdp::writeSdpaFile(f, p);
  const CliRun r = run("sdp solve " + f);
  ASSERT_EQ(r.code, 0) << r.out;
  for (const char* key : {"\"status\": \"optimal\"", "\"primal_objective\": ", "\"dual_objective\": ",
                          "\"iterations\": ", "\"solve_time_ms\": "})
    EXPECT_NE(r.out.find(key), std::string::npos) << key << " in " << r.out;
  EXPECT_EQ(r.out.front(), '{');
  EXPECT_EQ(r.out.find('\n'), r.out.size() - 1) << "one line: " << r.out;
  // the printed objective is the library's
  const double expect = scv::sdp::IpmSolver().solve(p).primal_objective;
  const size_t k = r.out.find("\"primal_objective\": ") + 20;
  EXPECT_NEAR(std::stod(r.out.substr(k)), expect, 1e-9 * (1 + std::fabs(expect)));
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
  EXPECT_NE(header(g).find(", 6 LMIs (the paper's 5 and the min-norm tie-break block"), std::string::npos)
      << header(g);
  // baseline solves no SDP; a step beyond the run is bad input
  EXPECT_EQ(run("sdp export " + std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml --step 2 --out " + f).code, 2);
  EXPECT_EQ(run("sdp export " + std::string(SCV_CONFIG_DIR) + "/scenarios/step.yaml --step 100000 --out " + f +
                " --set mpc.controller=lmi-ordinary --set mpc.lmi.time_budget_ms=0 --set duration_s=0.02")
                .code,
            2);
}
