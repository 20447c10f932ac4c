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
std::map<std::string, std::optional<double>> campaignMetrics(const RunSummary& s);

// A null metric fails its criterion; so does a run that did not complete (caller's business).
bool campaignPasses(const Campaign& c, const std::map<std::string, std::optional<double>>& m);

// Wilson score interval for k successes out of n at normal quantile z (1.96: 95 %); [0, 1] for n = 0.
std::pair<double, double> wilsonInterval(long k, long n, double z = 1.959963984540054);

// Shortest text that reads back as the same double (deterministic across runs).
std::string formatNumber(double v);

}  // namespace scv::hil
