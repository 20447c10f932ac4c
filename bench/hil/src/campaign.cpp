#include "scv/hil/campaign.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <random>

#include "scv/common/config.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::hil {

namespace fs = std::filesystem;
using scv::common::ConfigError;
using scv::common::ConfigReader;

std::vector<std::string> CampaignRun::sets() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : params) out.push_back(k + "=" + v);
  return out;
}

std::string formatNumber(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

const std::vector<std::string>& campaignMetricNames() {
  static const std::vector<std::string> names = {"settling_time_s",     "overshoot_pct",         "peak_planing_force_N",
                                                 "wall_contacts",       "rms_depth_error_m",     "max_abs_delta_f_rad",
                                                 "max_abs_delta_c_rad", "actuator_clipped_steps"};
  return names;
}

std::map<std::string, std::optional<double>> campaignMetrics(const RunSummary& s) {
  std::map<std::string, std::optional<double>> m;
  m["settling_time_s"] = s.settling_time_s;
  m["overshoot_pct"] = s.overshoot_pct;
  m["peak_planing_force_N"] = s.peak_planing_force_N;
  m["wall_contacts"] = static_cast<double>(s.wall_contacts);
  m["rms_depth_error_m"] = s.rms_depth_error_m;
  m["max_abs_delta_f_rad"] = s.max_abs_delta_rad ? std::optional<double>((*s.max_abs_delta_rad)[0]) : std::nullopt;
  m["max_abs_delta_c_rad"] = s.max_abs_delta_rad ? std::optional<double>((*s.max_abs_delta_rad)[1]) : std::nullopt;
  m["actuator_clipped_steps"] = static_cast<double>(s.actuator_clipped_steps);
  return m;
}

bool campaignPasses(const Campaign& c, const std::map<std::string, std::optional<double>>& m) {
  for (const CampaignPass& p : c.pass) {
    auto it = m.find(p.metric);
    if (it == m.end() || !it->second) return false;
    if (p.is_max ? !(*it->second <= p.bound) : !(*it->second >= p.bound)) return false;
  }
  return true;
}

std::pair<double, double> wilsonInterval(long k, long n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double nn = static_cast<double>(n), p = static_cast<double>(k) / nn, z2 = z * z;
  const double denom = 1.0 + z2 / nn;
  const double center = (p + z2 / (2.0 * nn)) / denom;
  const double half = z / denom * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn));
  return {std::max(0.0, center - half), std::min(1.0, center + half)};
}

namespace {

// A scenario key the base scenario rejects is reported at the campaign's key and line (the
// scenario loader would only say "--set", line 0).
void checkOverride(const Campaign& c, const ConfigReader& r, const std::string& key, const std::string& value) {
  try {
    (void)loadScenario(c.base, {key + "=" + value});
  } catch (const ConfigError& e) {
    r.fail(key, "rejected by the base scenario with " + key + "=" + value + ": " + e.reason);
  } catch (const std::invalid_argument& e) {
    r.fail(key, "rejected by the base scenario with " + key + "=" + value + ": " + e.what());
  }
}

}  // namespace

Campaign loadCampaign(const std::string& path) {
  Campaign c;
  c.file = path;
  const YAML::Node root = scv::common::loadYamlFile(path);
  ConfigReader r(root, path);
  const std::string base = r.string("base");
  fs::path bp(base);
  if (bp.is_relative()) bp = fs::path(path).parent_path() / bp;
  c.base = bp.lexically_normal().string();
  if (!fs::is_regular_file(c.base)) r.fail("base", "no such scenario file: " + c.base);
  try {
    (void)loadScenario(c.base);
  } catch (const ConfigError& e) {
    r.fail("base", std::string("the base scenario is invalid: ") + e.what());
  }
  c.runner = r.choice("runner", std::string("closed-loop"), {"closed-loop"});
  const int seed = r.integer("seed");
  if (seed < 0) r.fail("seed", "expected an integer >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.samples = r.integer("samples", 1);
  if (c.samples < 1) r.fail("samples", "expected an integer >= 1");

  ConfigReader g = r.child("grid");
  for (const auto& kv : g.node()) {
    const std::string key = kv.first.Scalar();
    std::vector<std::string> values = g.strings(key);
    if (values.empty()) g.fail(key, "expected at least one value");
    for (const auto& v : values) checkOverride(c, g, key, v);
    c.grid.emplace_back(key, std::move(values));
  }

  ConfigReader rr = r.child("random");
  for (const auto& kv : rr.node()) {
    const std::string key = kv.first.Scalar();
    ConfigReader d = rr.child(key);
    CampaignRandom cr;
    cr.key = key;
    const int kinds = d.has("uniform") + d.has("normal") + d.has("choice");
    if (kinds != 1)
      rr.fail(key, "expected exactly one of {uniform: [lo, hi]}, {normal: [mu, sigma]}, {choice: [a, b, ...]}");
    std::string probe;
    if (d.has("uniform")) {
      auto v = d.numbers("uniform", std::nullopt, 2);
      if (!(v[0] < v[1])) d.fail("uniform", "expected lo < hi");
      cr.kind = CampaignRandom::Kind::kUniform;
      cr.a = v[0];
      cr.b = v[1];
      probe = formatNumber(v[0]);
    } else if (d.has("normal")) {
      auto v = d.numbers("normal", std::nullopt, 2);
      if (!(v[1] > 0)) d.fail("normal", "expected sigma > 0");
      cr.kind = CampaignRandom::Kind::kNormal;
      cr.a = v[0];
      cr.b = v[1];
      probe = formatNumber(v[0]);
    } else {
      cr.choices = d.strings("choice");
      if (cr.choices.empty()) d.fail("choice", "expected at least one value");
      cr.kind = CampaignRandom::Kind::kChoice;
      for (const auto& v : cr.choices) checkOverride(c, rr, key, v);
    }
    d.rejectUnknown();
    if (!probe.empty()) checkOverride(c, rr, key, probe);
    c.random.push_back(std::move(cr));
  }

  ConfigReader p = r.child("pass");
  const auto& names = campaignMetricNames();
  for (const auto& kv : p.node()) {
    const std::string metric = kv.first.Scalar();
    if (std::find(names.begin(), names.end(), metric) == names.end()) {
      std::string all;
      for (const auto& n : names) all += (all.empty() ? "" : ", ") + n;
      p.fail(metric, "unknown metric (known: " + all + ")");
    }
    ConfigReader b = p.child(metric);
    if (b.has("max") == b.has("min")) p.fail(metric, "expected exactly one of {max: X} or {min: X}");
    CampaignPass cp;
    cp.metric = metric;
    cp.is_max = b.has("max");
    cp.bound = b.number(cp.is_max ? "max" : "min");
    c.pass.push_back(cp);
  }
  r.rejectUnknown();
  return c;
}

std::vector<CampaignRun> expandCampaign(const Campaign& c) {
  std::size_t points = 1;
  for (const auto& [k, vs] : c.grid) points *= vs.size();
  std::mt19937_64 rng(c.seed);
  std::vector<CampaignRun> runs;
  runs.reserve(points * static_cast<std::size_t>(c.samples));
  for (std::size_t pt = 0; pt < points; ++pt) {
    // mixed-radix digits of pt, the last grid key varying fastest
    std::vector<std::size_t> digit(c.grid.size());
    std::size_t rest = pt;
    for (std::size_t i = c.grid.size(); i-- > 0;) {
      digit[i] = rest % c.grid[i].second.size();
      rest /= c.grid[i].second.size();
    }
    for (int s = 0; s < c.samples; ++s) {
      CampaignRun run;
      run.index = static_cast<long>(runs.size());
      for (std::size_t i = 0; i < c.grid.size(); ++i)
        run.params.emplace_back(c.grid[i].first, c.grid[i].second[digit[i]]);
      for (const CampaignRandom& cr : c.random) {
        std::string v;
        switch (cr.kind) {
          case CampaignRandom::Kind::kUniform:
            v = formatNumber(std::uniform_real_distribution<double>(cr.a, cr.b)(rng));
            break;
          case CampaignRandom::Kind::kNormal:
            v = formatNumber(std::normal_distribution<double>(cr.a, cr.b)(rng));
            break;
          case CampaignRandom::Kind::kChoice:
            v = cr.choices[std::uniform_int_distribution<std::size_t>(0, cr.choices.size() - 1)(rng)];
            break;
        }
        run.params.emplace_back(cr.key, v);
      }
      runs.push_back(std::move(run));
    }
  }
  return runs;
}

}  // namespace scv::hil
