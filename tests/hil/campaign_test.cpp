// scvbench campaign: the run list from the file alone, the local executor's determinism across
// --jobs, --limit, resume, strict campaign files, and the Wilson interval.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "scv/common/config.hpp"
#include "scv/hil/campaign.hpp"

namespace fs = std::filesystem;

namespace {

const std::string kBin = std::string(SCV_BIN_DIR) + "/scvbench";

fs::path scratchRoot() { return fs::temp_directory_path() / ("scv-campaign-test-" + std::to_string(::getpid())); }

// The scratch directories go when the test program ends (a campaign's run directories add up).
struct RemoveScratch : ::testing::Environment {
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(scratchRoot(), ec);
  }
};
[[maybe_unused]] ::testing::Environment* const kRemoveScratch = ::testing::AddGlobalTestEnvironment(new RemoveScratch);

fs::path scratch(const std::string& name) {
  fs::path p = scratchRoot() / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A 2 x 2 grid x 2 samples of the paper's step, shortened to keep the test quick; the random
// draw makes every sample different, so a mix-up of runs between workers would show.
fs::path writeSmallCampaign(const fs::path& dir, const std::string& extra = "") {
  const fs::path f = dir / "small.yaml";
  std::ofstream(f) << "base: " << SCV_CONFIG_DIR << "/scenarios/step.yaml\n"
                   << "runner: closed-loop\nseed: 11\nsamples: 2\n"
                   << "grid:\n  duration_s: [0.3, 0.4]\n  reference.amplitude_m: [0.5, 1.0]\n"
                   << "random:\n  initial_state.z: {uniform: [-0.02, 0.02]}\n"
                   << "pass:\n  rms_depth_error_m: {max: 0.35}\n"
                   << extra;
  return f;
}

struct Cmd {
  int rc;
  std::string out;
};

Cmd run(const std::string& args) {
  const std::string cmd = kBin + " campaign " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int st = p ? ::pclose(p) : -1;
  return {WIFEXITED(st) ? WEXITSTATUS(st) : -1, out};
}

long lines(const std::string& s) { return static_cast<long>(std::count(s.begin(), s.end(), '\n')); }

}  // namespace

TEST(Campaign, RunListIsTheGridCrossProductTimesSamplesWithDrawsFromTheSeed) {
  const fs::path d = scratch("expand");
  const auto c = scv::hil::loadCampaign(writeSmallCampaign(d).string());
  const auto a = scv::hil::expandCampaign(c), b = scv::hil::expandCampaign(c);
  ASSERT_EQ(a.size(), 8u);
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].params, b[i].params);  // the file alone decides
    ASSERT_EQ(a[i].params.size(), 3u);
    EXPECT_EQ(a[i].params[0].second, i < 4 ? "0.3" : "0.4");        // first key outermost
    EXPECT_EQ(a[i].params[1].second, (i / 2) % 2 ? "1.0" : "0.5");  // samples innermost
    const double z = std::stod(a[i].params[2].second);
    EXPECT_GE(z, -0.02);
    EXPECT_LE(z, 0.02);
  }
  EXPECT_NE(a[0].params[2].second, a[1].params[2].second);
}

TEST(Campaign, WilsonIntervalMatchesTheClosedForm) {
  // k = 8 of n = 10, z = 1.96: p = 0.8, z^2 = 3.8416, denom = 1.38416,
  // center = (0.8 + 0.19208) / 1.38416 = 0.716738, half = 1.96 / 1.38416 * sqrt(0.016 + 0.009604)
  // = 1.416021 * 0.160013 = 0.226582 -> [0.490156, 0.943320].
  const auto [lo, hi] = scv::hil::wilsonInterval(8, 10, 1.96);
  EXPECT_NEAR(lo, 0.490156, 1e-5);
  EXPECT_NEAR(hi, 0.943320, 1e-5);
  const auto [lo0, hi0] = scv::hil::wilsonInterval(0, 0);
  EXPECT_EQ(lo0, 0.0);
  EXPECT_EQ(hi0, 1.0);
  EXPECT_GT(scv::hil::wilsonInterval(10, 10).first, 0.6);  // all passed is not certainty
  EXPECT_LT(scv::hil::wilsonInterval(10, 10).first, 0.8);
}

TEST(Campaign, ResultsAreByteIdenticalWithOneAndTwoJobs) {
  const fs::path d = scratch("jobs");
  const fs::path f = writeSmallCampaign(d);
  const Cmd one = run(f.string() + " --out " + (d / "j1").string() + " --jobs 1");
  const Cmd two = run(f.string() + " --out " + (d / "j2").string() + " --jobs 2");
  ASSERT_EQ(one.rc, 0) << one.out;
  ASSERT_EQ(two.rc, 0) << two.out;
  const std::string r1 = slurp(d / "j1/results.csv"), r2 = slurp(d / "j2/results.csv");
  EXPECT_EQ(lines(r1), 9);  // header + 8 runs
  EXPECT_EQ(r1, r2);
  EXPECT_NE(r1.find("index,duration_s,reference.amplitude_m,initial_state.z,settling_time_s"), std::string::npos);
  EXPECT_EQ(lines(slurp(d / "j2/timing.csv")), 9);
  // every row: a completed, ok run whose campaign verdict is its criterion (rms <= 0.35) applied
  std::istringstream rows(r1);
  std::string row;
  std::getline(rows, row);
  EXPECT_NE(row.find(",actuator_clipped_steps,fault_detection_latency_s,faults_undetected,status,run_verdict,verdict"),
            std::string::npos)
      << row;
  long passed = 0, n = 0;
  while (std::getline(rows, row)) {
    std::vector<std::string> f;
    std::stringstream ss(row);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    ASSERT_EQ(f.size(), 17u) << row;
    EXPECT_EQ(f[14], "completed") << row;
    EXPECT_EQ(f[15], "ok") << row;
    const bool pass = std::stod(f[8]) <= 0.35;
    EXPECT_EQ(f[16], pass ? "pass" : "fail") << row;
    passed += pass;
    ++n;
  }
  EXPECT_EQ(n, 8);
  EXPECT_GT(passed, 0);  // both verdicts occur, so the criterion is exercised both ways
  EXPECT_LT(passed, n);
  EXPECT_NE(slurp(d / "j1/summary.json").find("\"passed\": " + std::to_string(passed) + ","), std::string::npos);
  const std::string s = slurp(d / "j1/summary.json");
  EXPECT_NE(s.find("\"done\": 8"), std::string::npos) << s;
  EXPECT_NE(s.find("\"pass_rate_wilson95\": ["), std::string::npos) << s;
}

TEST(Campaign, LimitRunsTheFirstKAndASecondInvocationRedoesNothing) {
  const fs::path d = scratch("resume");
  const fs::path f = writeSmallCampaign(d), out = d / "out";
  const Cmd first = run(f.string() + " --out " + out.string() + " --limit 3 --jobs 2");
  ASSERT_EQ(first.rc, 0) << first.out;
  EXPECT_EQ(lines(slurp(out / "results.csv")), 4);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(fs::exists(out / "runs" / std::to_string(i) / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "runs/3"));
  const auto t2 = fs::last_write_time(out / "runs/2/summary.json");

  const Cmd again = run(f.string() + " --out " + out.string() + " --jobs 2");
  ASSERT_EQ(again.rc, 0) << again.out;
  EXPECT_NE(again.out.find("8 runs, 3 already done, 5 run now"), std::string::npos) << again.out;
  EXPECT_EQ(fs::last_write_time(out / "runs/2/summary.json"), t2);
  const Cmd third = run(f.string() + " --out " + out.string());
  EXPECT_NE(third.out.find("8 runs, 8 already done, 0 run now"), std::string::npos) << third.out;

  // the resumed campaign's results equal an uninterrupted one's
  const fs::path full = d / "full";
  ASSERT_EQ(run(f.string() + " --out " + full.string()).rc, 0);
  EXPECT_EQ(slurp(out / "results.csv"), slurp(full / "results.csv"));
}

TEST(Campaign, BadFilesExit2NamingFileKeyAndLine) {
  const fs::path d = scratch("bad");
  const fs::path f1 = writeSmallCampaign(d, "bogus: 1\n");
  Cmd r = run(f1.string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("small.yaml:12: key 'bogus': unknown key"), std::string::npos) << r.out;

  const fs::path f2 = d / "metric.yaml";
  std::ofstream(f2) << "base: " << SCV_CONFIG_DIR << "/scenarios/step.yaml\nseed: 1\n"
                    << "pass:\n  settling_time: {max: 1}\n";
  r = run(f2.string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("metric.yaml:4: key 'pass.settling_time': unknown metric"), std::string::npos) << r.out;

  const fs::path f3 = d / "key.yaml";
  std::ofstream(f3) << "base: " << SCV_CONFIG_DIR << "/scenarios/step.yaml\nseed: 1\n"
                    << "grid:\n  mpc.controlr: [baseline]\n";
  r = run(f3.string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("key.yaml:4: key 'grid.mpc.controlr': rejected by the base scenario"), std::string::npos)
      << r.out;

  const fs::path f4 = d / "dist.yaml";
  std::ofstream(f4) << "base: " << SCV_CONFIG_DIR << "/scenarios/step.yaml\nseed: 1\nsamples: 2\n"
                    << "random:\n  initial_state.z: {uniform: [0.1, -0.1]}\n";
  r = run(f4.string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("dist.yaml:5: key 'random.initial_state.z.uniform': expected lo < hi"), std::string::npos)
      << r.out;
  EXPECT_FALSE(fs::exists(d / "o"));  // nothing written before the file is valid
}

TEST(Campaign, BadExecutorRunnerAndDomainsExit2NamingFileKeyAndLine) {
  const fs::path d = scratch("bad-exec");
  const std::string head = std::string("base: ") + SCV_CONFIG_DIR + "/scenarios/step.yaml\nseed: 1\n";
  struct Case {
    std::string body, expect;
  } cases[] = {
      {"executor: pbs\n", "e.yaml:3: key 'executor'"},
      {"runner: simulate\n", "e.yaml:3: key 'runner'"},
      {"domains: [151, 153]\n", "e.yaml:3: key 'domains': only the run runner"},
      {"runner: run\ndomains: [153, 151]\n", "e.yaml:4: key 'domains': expected [lo, hi]"},
      {"slurm:\n  runs_per_task: -1\n", "e.yaml:4: key 'slurm.runs_per_task'"},
      {"slurm:\n  partition: x\n", "e.yaml:4: key 'slurm.partition': unknown key"},
      {"report:\n  worst_by: nothing\n", "e.yaml:4: key 'report.worst_by': unknown metric"},
      {"keep: some\n", "e.yaml:3: key 'keep'"},
  };
  for (const auto& cs : cases) {
    std::ofstream(d / "e.yaml") << head << cs.body;
    const Cmd r = run((d / "e.yaml").string() + " --out " + (d / "o").string());
    EXPECT_EQ(r.rc, 2) << cs.body << r.out;
    EXPECT_NE(r.out.find(cs.expect), std::string::npos) << cs.body << r.out;
  }
  std::ofstream(d / "e.yaml") << head;
  Cmd r = run((d / "e.yaml").string() + " --out " + (d / "o").string() + " --executor pbs");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("--executor: unknown executor 'pbs'"), std::string::npos) << r.out;
  std::ofstream(d / "e.yaml") << head << "runner: run\ndomains: [151, 152]\n";
  r = run((d / "e.yaml").string() + " --out " + (d / "o").string() + " --jobs 3");
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("key 'domains' gives 2"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(d / "o"));
}

TEST(Campaign, SlurmExecutorWithoutSlurmFailsNamingWhatIsMissing) {
  const fs::path d = scratch("noslurm");
  const fs::path f = writeSmallCampaign(d);
  const std::string cmd = "PATH=/nonexistent " + kBin + " campaign " + f.string() + " --out " + (d / "o").string() +
                          " --executor slurm 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (p && fgets(buf, sizeof buf, p)) out += buf;
  const int st = ::pclose(p);
  EXPECT_EQ(WEXITSTATUS(st), 1) << out;
  EXPECT_NE(out.find("'sbatch' not found on PATH (install slurm-wlm"), std::string::npos) << out;
  EXPECT_FALSE(fs::exists(d / "o/runs/0"));
}

// The run runner: each run through the DDS lockstep bench (scvbench run), the parallel runs on
// distinct domains of the campaign's range; the same deterministic columns as closed-loop, and the
// same metrics as the in-process loop for these short steps.
TEST(Campaign, RunRunnerUsesTheDdsBenchOnDistinctDomains) {
  const fs::path d = scratch("runner-run");
  const fs::path f = d / "run.yaml";
  const std::string common = std::string("base: ") + SCV_CONFIG_DIR + "/scenarios/step.yaml\nseed: 3\nsamples: 2\n" +
                             "grid:\n  duration_s: [0.2]\n  reference.amplitude_m: [0.5, 1.0]\n";
  std::ofstream(f) << common << "runner: run\ndomains: [151, 153]\n";
  std::ofstream(d / "cl.yaml") << common << "runner: closed-loop\n";
  const Cmd r = run(f.string() + " --out " + (d / "o").string() + " --jobs 2");
  ASSERT_EQ(r.rc, 0) << r.out;
  const Cmd cl = run((d / "cl.yaml").string() + " --out " + (d / "cl").string());
  ASSERT_EQ(cl.rc, 0) << cl.out;
  const std::string rr = slurp(d / "o/results.csv"), rc = slurp(d / "cl/results.csv");
  EXPECT_EQ(lines(rr), 5);
  EXPECT_EQ(rr.substr(0, rr.find('\n')), rc.substr(0, rc.find('\n')));  // same columns
  EXPECT_EQ(rr, rc);  // lockstep bench == in-process loop on these runs
  std::set<std::string> domains;
  for (int i = 0; i < 4; ++i) {
    const std::string s = slurp(d / "o/runs" / std::to_string(i) / "summary.json");
    const auto at = s.find("\"domain\": ");
    ASSERT_NE(at, std::string::npos) << "run " << i << " is not a scvbench run: " << s.substr(0, 200);
    const int dom = std::stoi(s.substr(at + 10));
    EXPECT_GE(dom, 151);
    EXPECT_LE(dom, 153);
    domains.insert(std::to_string(dom));
  }
  EXPECT_GE(domains.size(), 2u);  // two workers at a time: two domains

  // the report's worst run is reproduced by its `scvbench run` command (on the range's first domain)
  const std::string md = slurp(d / "o/report/report.md");
  const auto at = md.find("### run ");
  ASSERT_NE(at, std::string::npos) << md;
  const long worst = std::stol(md.substr(at + 8));
  const auto c0 = md.find("```sh\n", at) + 6, c1 = md.find("\n```", c0);
  const std::string cmd = md.substr(c0, c1 - c0);
  EXPECT_NE(cmd.find(" run "), std::string::npos) << cmd;
  EXPECT_NE(cmd.find(" --domain 151"), std::string::npos) << cmd;
  ASSERT_EQ(std::system(("cd " + d.string() + " && " + cmd + " >/dev/null 2>&1").c_str()), 0) << cmd;
  EXPECT_EQ(scv::hil::campaignMetricsFromSummary((d / ("repro-" + std::to_string(worst)) / "summary.json").string()),
            scv::hil::campaignMetricsFromSummary((d / "o/runs" / std::to_string(worst) / "summary.json").string()));
}

// DIR/report/: report.md lists counts, the pass rate with its interval, quantiles and the worst run
// by the criterion's margin, with a command that reproduces that run's metrics; SVG figures.
TEST(Campaign, ReportListsTheWorstRunWithACommandThatReproducesIt) {
  const fs::path d = scratch("report");
  const fs::path f = writeSmallCampaign(d, "report:\n  worst_by: rms_depth_error_m\n  worst: 2\n");
  ASSERT_EQ(run(f.string() + " --out " + (d / "o").string() + " --jobs 2").rc, 0);
  const std::string md = slurp(d / "o/report/report.md");
  ASSERT_FALSE(md.empty());
  EXPECT_NE(md.find("| 8 | 8 | 8 | 0 |"), std::string::npos) << md;
  EXPECT_NE(md.find("95 % Wilson interval"), std::string::npos);
  EXPECT_NE(md.find("| rms_depth_error_m | 8 |"), std::string::npos) << md;
  // the worst run: the largest rms (criterion max 0.35: smallest margin), from results.csv
  std::istringstream rows(slurp(d / "o/results.csv"));
  std::string row;
  std::getline(rows, row);
  long worst = -1;
  double worst_rms = -1;
  while (std::getline(rows, row)) {
    std::vector<std::string> c;
    std::stringstream ss(row);
    for (std::string x; std::getline(ss, x, ',');) c.push_back(x);
    if (std::stod(c[8]) > worst_rms) {
      worst_rms = std::stod(c[8]);
      worst = std::stol(c[0]);
    }
  }
  const auto at = md.find("### run " + std::to_string(worst) + ": rms_depth_error_m = ");
  ASSERT_NE(at, std::string::npos) << md;
  EXPECT_LT(at, md.find("### run ", at + 1) == std::string::npos ? md.size() : md.find("### run ", at + 1));
  EXPECT_EQ(md.find("### run "), at);  // listed first
  const auto c0 = md.find("```sh\n", at) + 6, c1 = md.find("\n```", c0);
  const std::string cmd = md.substr(c0, c1 - c0);
  EXPECT_NE(cmd.find(" closed-loop "), std::string::npos) << cmd;
  const std::string sh = "cd " + d.string() + " && " + cmd + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(sh.c_str()), 0) << cmd;
  // the reproduced run's summary metrics equal the campaign run's
  const auto a =
      scv::hil::campaignMetricsFromSummary((d / ("repro-" + std::to_string(worst)) / "summary.json").string());
  const auto b = scv::hil::campaignMetricsFromSummary((d / "o/runs" / std::to_string(worst) / "summary.json").string());
  EXPECT_EQ(a, b);
  ASSERT_TRUE(a.at("rms_depth_error_m"));
  EXPECT_EQ(scv::hil::formatNumber(*a.at("rms_depth_error_m")), scv::hil::formatNumber(worst_rms));
  // figures: a histogram per metric, the criterion's metric against each parameter, the 2-D map
  for (const char* svg : {"hist_rms_depth_error_m.svg", "scatter_rms_depth_error_m_vs_initial_state_z.svg"}) {
    const std::string s = slurp(d / "o/report" / svg);
    EXPECT_NE(s.find("<svg"), std::string::npos) << svg;
    EXPECT_NE(s.find("</svg>"), std::string::npos) << svg;
  }
  // two grid keys: the pass/fail map, one cell per grid point with its passed/done count
  const std::string map = slurp(d / "o/report/passmap.svg");
  long cells = 0;
  for (const char* k : {">0/2<", ">1/2<", ">2/2<"})
    for (auto p = map.find(k); p != std::string::npos; p = map.find(k, p + 1)) ++cells;
  EXPECT_EQ(cells, 4) << map;
}

// $name keys are campaign variables: recorded as parameters, not applied, substituted for ${name}
// in the other values (a fault's random onset); the substituted values are what is validated.
TEST(Campaign, VariablesAreSubstitutedIntoTheOtherValuesAndValidatedThere) {
  const fs::path d = scratch("vars");
  const std::string head = std::string("base: ") + SCV_CONFIG_DIR + "/scenarios/step.yaml\nseed: 5\nsamples: 3\n";
  std::ofstream(d / "v.yaml") << head
                              << "grid:\n  faults: [\"[{id: f, kind: sensor.bias, target: z, start_s: ${onset}, "
                                 "params: {offset: 0.05}}]\"]\n"
                              << "random:\n  $onset: {uniform: [0.1, 0.5]}\n";
  const auto c = scv::hil::loadCampaign((d / "v.yaml").string());
  const auto runs = scv::hil::expandCampaign(c);
  ASSERT_EQ(runs.size(), 3u);
  for (const auto& r : runs) {
    ASSERT_EQ(r.params.size(), 2u);
    EXPECT_EQ(r.params[1].first, "$onset");
    const auto sets = r.sets();
    ASSERT_EQ(sets.size(), 1u);  // the variable itself is not a scenario key
    EXPECT_NE(sets[0].find("start_s: " + r.params[1].second + ","), std::string::npos) << sets[0];
    const double onset = std::stod(r.params[1].second);
    EXPECT_GE(onset, 0.1);
    EXPECT_LE(onset, 0.5);
  }
  // an onset range that makes the fault invalid is caught at the key using it
  std::ofstream(d / "bad.yaml") << head
                                << "grid:\n  faults: [\"[{id: f, kind: sensor.bias, target: z, start_s: ${onset}}]\"]\n"
                                << "random:\n  $onset: {uniform: [-2, -1]}\n";
  Cmd r = run((d / "bad.yaml").string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("bad.yaml:5: key 'grid.faults': rejected by the base scenario with faults=[{id: f, kind: "
                       "sensor.bias, target: z, start_s: -2}]: "),
            std::string::npos)
      << r.out;
  std::ofstream(d / "name.yaml") << head << "random:\n  $on-set: {uniform: [0, 1]}\n";
  r = run((d / "name.yaml").string() + " --out " + (d / "o").string());
  EXPECT_EQ(r.rc, 2);
  EXPECT_NE(r.out.find("name.yaml:5: key 'random.$on-set': a variable name"), std::string::npos) << r.out;
}

// Every example campaign of config/campaigns/ is valid and its first run completes.
TEST(Campaign, ExampleCampaignsLoadAndTheirFirstRunCompletes) {
  const fs::path d = scratch("examples");
  long n = 0;
  for (const auto& e : fs::directory_iterator(fs::path(SCV_CONFIG_DIR) / "campaigns")) {
    if (e.path().extension() != ".yaml") continue;
    ++n;
    EXPECT_NO_THROW((void)scv::hil::expandCampaign(scv::hil::loadCampaign(e.path().string()))) << e.path();
    const fs::path out = d / e.path().stem();
    const Cmd r = run(e.path().string() + " --out " + out.string() + " --limit 1");
    EXPECT_EQ(r.rc, 0) << e.path() << r.out;
    EXPECT_NE(slurp(out / "results.csv").find("\n0,"), std::string::npos) << e.path();
    EXPECT_TRUE(fs::exists(out / "report/report.md")) << e.path();
  }
  EXPECT_GE(n, 4);  // step-sweep, robustness-step, robustness-constrained, fault-onsets
}
