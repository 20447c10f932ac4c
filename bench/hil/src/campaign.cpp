#include "scv/hil/campaign.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>

#include <yaml-cpp/yaml.h>

#include "scv/common/config.hpp"
#include "scv/faults/fault_schedule.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::hil {

namespace fs = std::filesystem;
using scv::common::ConfigError;
using scv::common::ConfigReader;

namespace {

// ${name} in `text` -> the value of variable $name in vars (unknown names are left as they are).
std::string substitute(const std::string& text, const std::vector<std::pair<std::string, std::string>>& vars) {
  std::string out;
  for (std::size_t i = 0; i < text.size();) {
    const auto open = text.find("${", i);
    if (open == std::string::npos) {
      out += text.substr(i);
      break;
    }
    const auto close = text.find('}', open);
    if (close == std::string::npos) {
      out += text.substr(i);
      break;
    }
    out += text.substr(i, open - i);
    const std::string name = "$" + text.substr(open + 2, close - open - 2);
    auto it = std::find_if(vars.begin(), vars.end(), [&](const auto& kv) { return kv.first == name; });
    out += it != vars.end() ? it->second : text.substr(open, close - open + 1);
    i = close + 1;
  }
  return out;
}

}  // namespace

std::vector<std::string> CampaignRun::sets() const {
  std::vector<std::string> out;
  for (const auto& [k, v] : params)
    if (k.empty() || k[0] != '$') out.push_back(k + "=" + substitute(v, params));
  return out;
}

std::string formatNumber(double v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

const std::vector<std::string>& campaignMetricNames() {
  static const std::vector<std::string> names = {
      "settling_time_s",           "overshoot_pct",       "peak_planing_force_N", "wall_contacts",
      "rms_depth_error_m",         "max_abs_delta_f_rad", "max_abs_delta_c_rad",  "actuator_clipped_steps",
      "fault_detection_latency_s", "faults_undetected"};
  return names;
}

namespace {

std::optional<double> jsonNumber(const YAML::Node& n) {
  if (!n || !n.IsScalar() || n.Scalar() == "null" || n.Scalar() == "~") return std::nullopt;
  const std::string& t = n.Scalar();
  double v = 0.0;
  auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (res.ec != std::errc() || res.ptr != t.data() + t.size()) return std::nullopt;
  return v;
}

}  // namespace

std::map<std::string, std::optional<double>> campaignMetricsFromSummary(const std::string& summary_json,
                                                                        std::string* verdict, bool* completed) {
  YAML::Node s;
  try {
    s = YAML::LoadFile(summary_json);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error("cannot read " + summary_json + ": " + e.what());
  }
  std::map<std::string, std::optional<double>> m;
  for (const char* k : {"settling_time_s", "overshoot_pct", "peak_planing_force_N", "wall_contacts",
                        "rms_depth_error_m", "actuator_clipped_steps"})
    m[k] = jsonNumber(s[k]);
  const YAML::Node d = s["max_abs_delta_rad"];
  m["max_abs_delta_f_rad"] = d && d.IsSequence() && d.size() == 2 ? jsonNumber(d[0]) : std::nullopt;
  m["max_abs_delta_c_rad"] = d && d.IsSequence() && d.size() == 2 ? jsonNumber(d[1]) : std::nullopt;
  std::optional<double> latency;
  long undetected = 0, faults = 0;
  if (const YAML::Node f = s["faults"]; f && f.IsSequence()) {
    for (const auto& e : f) {
      ++faults;
      const auto l = jsonNumber(e["detection_latency_s"]);
      if (!l) {
        ++undetected;
      } else if (!latency || *l > *latency) {
        latency = l;
      }
    }
  }
  m["fault_detection_latency_s"] = faults > 0 && undetected == 0 ? latency : std::nullopt;
  m["faults_undetected"] = static_cast<double>(undetected);
  if (verdict) *verdict = s["verdict"] && s["verdict"].IsScalar() ? s["verdict"].Scalar() : "";
  if (completed) *completed = s["completed"] && s["completed"].IsScalar() && s["completed"].Scalar() == "true";
  return m;
}

namespace {

std::string shellWord(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-.,/=:+@%") ==
                        std::string::npos)
    return s;
  std::string q = "'";
  for (char ch : s) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

}  // namespace

std::string campaignReproCommand(const Campaign& c, const CampaignRun& run, const std::string& bin,
                                 const std::string& out_dir) {
  std::string cmd = shellWord(bin) + (c.runner == "run" ? " run " : " closed-loop ") + shellWord(c.base);
  for (const auto& s : run.sets()) cmd += " --set " + shellWord(s);
  if (c.runner == "run") cmd += " --quiet";
  if (c.runner == "run" && c.domains) cmd += " --domain " + std::to_string(c.domains->first);
  cmd += " --out " + shellWord(out_dir);
  return cmd;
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
  if (!key.empty() && key[0] == '$') return;  // a variable: checked where it is used
  try {
    const Scenario s = loadScenario(c.base, {key + "=" + value});
    (void)scv::faults::parseFaults(s.faults, s.file);  // the faults are checked when a run starts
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
  c.runner = r.choice("runner", std::string("closed-loop"), {"closed-loop", "run"});
  c.keep = r.choice("keep", std::string("all"), {"all", "summary"});
  c.executor = r.choice("executor", std::string("local"), {"local", "slurm"});
  if (r.has("domains")) {
    const auto d = r.numbers("domains", std::nullopt, 2);
    const auto whole = [](double x) { return std::floor(x) == x && x >= 0 && x <= 232; };
    if (!whole(d[0]) || !whole(d[1]) || d[0] > d[1])
      r.fail("domains", "expected [lo, hi], integers 0 <= lo <= hi <= 232");
    if (c.runner != "run") r.fail("domains", "only the run runner uses DDS domains (runner: run)");
    c.domains = std::make_pair(static_cast<int>(d[0]), static_cast<int>(d[1]));
  }
  {
    ConfigReader sl = r.child("slurm");
    c.runs_per_task = sl.integer("runs_per_task", 0);
    if (c.runs_per_task < 0) sl.fail("runs_per_task", "expected an integer >= 0 (0: automatic)");
    c.sbatch_args = sl.strings("sbatch_args", std::vector<std::string>{});
    sl.rejectUnknown();
  }
  const int seed = r.integer("seed");
  if (seed < 0) r.fail("seed", "expected an integer >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.samples = r.integer("samples", 1);
  if (c.samples < 1) r.fail("samples", "expected an integer >= 1");

  // Scenario overrides are checked once every variable ($name keys, substituted for ${name} in the
  // other values) has a probe value: its first grid value or its distribution's lo / mu / first choice.
  struct Deferred {
    ConfigReader reader;
    std::string key, value;
  };
  std::vector<Deferred> deferred;
  std::vector<std::pair<std::string, std::string>> vars;
  ConfigReader g = r.child("grid");
  for (const auto& kv : g.node()) {
    const std::string key = kv.first.Scalar();
    std::vector<std::string> values = g.strings(key);
    if (values.empty()) g.fail(key, "expected at least one value");
    for (const auto& v : values) deferred.push_back({g, key, v});
    vars.emplace_back(key, values.front());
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
      for (const auto& v : cr.choices) deferred.push_back({rr, key, v});
      probe = cr.choices.front();
    }
    d.rejectUnknown();
    deferred.push_back({rr, key, probe});
    vars.emplace_back(key, probe);
    c.random.push_back(std::move(cr));
  }

  for (const auto& [k, v] : vars)
    if (k[0] == '$' &&
        (k.size() < 2 || k.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_", 1) !=
                             std::string::npos))
      (std::find_if(c.grid.begin(), c.grid.end(), [&](const auto& e) { return e.first == k; }) != c.grid.end() ? g : rr)
          .fail(k, "a variable name is $ followed by [A-Za-z0-9_]");
  for (const Deferred& d : deferred) checkOverride(c, d.reader, d.key, substitute(d.value, vars));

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
  {
    ConfigReader rep = r.child("report");
    c.worst_by = rep.string("worst_by", c.pass.empty() ? std::string("rms_depth_error_m") : c.pass.front().metric);
    if (std::find(names.begin(), names.end(), c.worst_by) == names.end())
      rep.fail("worst_by", "unknown metric '" + c.worst_by + "'");
    c.worst_count = rep.integer("worst", 5);
    std::vector<std::string> params;
    for (const auto& [k, v] : c.grid) params.push_back(k);
    for (const auto& x : c.random) params.push_back(x.key);
    const bool varies_controller = std::find(params.begin(), params.end(), "mpc.controller") != params.end();
    c.group_by = rep.string("group_by", varies_controller ? std::string("mpc.controller") : std::string());
    if (!c.group_by.empty() && std::find(params.begin(), params.end(), c.group_by) == params.end())
      rep.fail("group_by", "'" + c.group_by + "' is not a grid or random key of this campaign");
    if (c.worst_count < 1) rep.fail("worst", "expected an integer >= 1");
    rep.rejectUnknown();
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
