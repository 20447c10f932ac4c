#pragma once
// Campaigns (`scvbench campaign`): a base scenario swept over a grid of scenario keys and random
// draws, a number of samples per grid point, and pass criteria on summary metrics. The run list is
// a function of the campaign file alone, so any executor and any number of jobs gives the same
// runs with the same parameters.
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "scv/hil/metrics.hpp"

namespace scv::hil {

struct CampaignRandom {
  enum class Kind { kUniform, kNormal, kChoice } kind = Kind::kUniform;
  std::string key;
  double a = 0.0, b = 0.0;           // uniform [lo, hi] / normal (mu, sigma)
  std::vector<std::string> choices;  // choice
};

struct CampaignPass {
  std::string metric;
  bool is_max = true;  // metric <= bound (max) or metric >= bound (min)
  double bound = 0.0;
};

struct Campaign {
  std::string file;
  std::string base;  // scenario path, resolved against the campaign file's directory
  std::string runner = "closed-loop";
  std::uint64_t seed = 0;
  int samples = 1;
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;  // in file order
  std::vector<CampaignRandom> random;                                  // in file order
  std::vector<CampaignPass> pass;
  // `executor`: local (default) or slurm; the command line's --executor overrides it.
  std::string executor = "local";
  // `domains: [lo, hi]` (runner run): the DDS domain ids the parallel `scvbench run`s take, one
  // per worker at a time (claimed by a lock in /tmp). Absent: scvbench run's own free-domain pick.
  std::optional<std::pair<int, int>> domains;
  // `slurm: {runs_per_task: N, sbatch_args: [...]}`: runs per array task (0 = automatic), extra
  // sbatch arguments (e.g. --partition=...).
  int runs_per_task = 0;
  std::vector<std::string> sbatch_args;
  // `report: {worst_by: METRIC, worst: N}`: the worst runs of report.md, by that metric's margin to
  // its pass criterion (default: the first criterion's metric; without criteria, the largest value).
  std::string worst_by;
  // `keep`: all (default: every run directory keeps its recording) or summary (only summary.json,
  // metrics.txt, scenario.resolved.yaml and run.log: ~10 kB a run instead of ~80 kB).
  std::string keep = "all";
  int worst_count = 5;
  // `report: {group_by: KEY}`: the parameter whose values split the histograms and pass rates
  // (default: mpc.controller when the campaign varies it).
  std::string group_by;
};

struct CampaignRun {
  long index = 0;
  std::vector<std::pair<std::string, std::string>> params;  // grid keys then random keys: key, value
  std::vector<std::string> sets() const;                    // "key=value" overrides
};

// Strict: unknown keys, bad values, unknown metrics and scenario keys the base scenario rejects
// -> scv::common::ConfigError naming the campaign file, the key and its line.
Campaign loadCampaign(const std::string& path);

// Grid cross product (first key outermost) x samples (innermost); random draws from one
// std::mt19937_64 seeded by `seed`, in run order and, within a run, in file order.
std::vector<CampaignRun> expandCampaign(const Campaign& c);

// The deterministic metrics a campaign records (results.csv columns, pass criteria): no wall-clock
// figures.
const std::vector<std::string>& campaignMetricNames();

// The metrics read back from a run directory's summary.json (either runner writes one);
// verdict: its `verdict` (empty when absent). Extra metrics: fault_detection_latency_s (the largest
// detection latency over the injected faults; null with no fault or one undetected) and
// faults_undetected. Throws std::runtime_error when the file cannot be read.
std::map<std::string, std::optional<double>> campaignMetricsFromSummary(const std::string& summary_json,
                                                                        std::string* verdict = nullptr,
                                                                        bool* completed = nullptr);

// The one command that reproduces run `run` outside the campaign (scvbench closed-loop / run with
// the run's --set overrides), shell-quoted; `bin` is the scvbench path to print.
std::string campaignReproCommand(const Campaign& c, const CampaignRun& run, const std::string& bin,
                                 const std::string& out_dir);

// A null metric fails its criterion; so does a run that did not complete (caller's business).
bool campaignPasses(const Campaign& c, const std::map<std::string, std::optional<double>>& m);

// One gathered run (a results.csv row).
struct CampaignRow {
  long index = 0;
  std::string status;       // completed / failed / error
  std::string run_verdict;  // the run's summary.json verdict
  bool pass = false;
  std::map<std::string, std::optional<double>> metrics;
};

// DIR/report/: report.md (counts, pass rate with its Wilson interval, metric quantiles, the worst
// runs by c.worst_by's margin with the command reproducing each) and SVG figures: a histogram of
// each metric (one per controller when the campaign varies mpc.controller), each metric against
// each numeric parameter, and a pass/fail map when the grid has two keys. rows: the done runs, in
// run order; runs: the selected run list. bin: the scvbench path written into the commands.
void writeCampaignReport(const Campaign& c, const std::vector<CampaignRun>& runs, const std::vector<CampaignRow>& rows,
                         const std::string& out_dir, const std::string& bin);

// Wilson score interval for k successes out of n at normal quantile z (1.96: 95 %); [0, 1] for n = 0.
std::pair<double, double> wilsonInterval(long k, long n, double z = 1.959963984540054);

// Shortest text that reads back as the same double (deterministic across runs).
std::string formatNumber(double v);

}  // namespace scv::hil
