// scvbench roa: the largest depth step each controller settles (region of attraction along the
// step axis), by a coarse scan and a bisection over reference.amplitude_m on the in-process loop.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <optional>
#include <sstream>

#include "command.hpp"
#include "scv/common/config.hpp"
#include "scv/hil/roa.hpp"
#include "scv/hil/scenario.hpp"

namespace {

const char* kUsage =
    "usage: scvbench roa SCENARIO.yaml --controllers a,b,c [--set key=value ...] [--max-amplitude M]\n"
    "                    [--resolution R] [--settle-limit S] [--scan-points P] [--out DIR] [--quiet]\n"
    "  Per controller and direction (down: a positive step, deeper; up: a negative one), the largest\n"
    "  step amplitude |reference.amplitude_m| the in-process loop (as `scvbench closed-loop`) settles.\n"
    "  Settles: the run completes, settling_time_s (2 % band) is not null and <= S, no control step\n"
    "  has status invalid_input, and the metrics are finite.\n"
    "  Search: a coarse scan at M/P, 2M/P, ..., M up to the first failure F, then a bisection between\n"
    "  the last pass before F and F down to R. It assumes the outcome is monotone in the amplitude\n"
    "  (settles up to some A, not beyond): the scan's first failure is reported beside the result.\n"
    "  --controllers  comma-separated mpc.controller names (default: the scenario's)\n"
    "  --max-amplitude M  largest amplitude tried, m (default 5)\n"
    "  --resolution R     bisection stops when the bracket is <= R, m (default 0.01)\n"
    "  --settle-limit S   s (default 0.8 duration_s: the last fifth of the run inside the band)\n"
    "  --scan-points P    coarse scan points (default 10)\n"
    "  --out DIR          writes DIR/roa.json (per controller and direction: amplitude_m, the\n"
    "                     criterion, every run made) and DIR/roa.md (default runs/<name>-roa)\n"
    "  The Markdown table is also printed. Exit: 0 done, 1 failed, 2 bad input (naming the flag,\n"
    "  or the scenario's file, key and line).\n";

int bad(const std::string& msg) {
  std::cerr << "scvbench roa: " << msg << "\n";
  return scv::cli::kExitBadInput;
}

// A number > 0 for flag, else nullopt (the message printed by the caller).
std::optional<double> positive(const std::string& v) {
  std::istringstream is(v);
  double x = 0.0;
  char rest = 0;
  if (!(is >> x) || (is >> rest) || !std::isfinite(x) || !(x > 0.0)) return std::nullopt;
  return x;
}

int runRoaCommand(const std::vector<std::string>& args) {
  std::optional<std::string> scenario_path, out_dir, controllers;
  scv::hil::RoaOptions opt;
  bool quiet = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    }
    if (a == "--quiet") {
      quiet = true;
      continue;
    }
    if (a == "--out" || a == "--set" || a == "--controllers" || a == "--max-amplitude" || a == "--resolution" ||
        a == "--settle-limit" || a == "--scan-points") {
      if (i + 1 >= args.size()) return bad("missing value after " + a + "\n" + kUsage);
      const std::string& v = args[++i];
      if (a == "--out") {
        if (scv::cli::emptyOutDir("roa", v)) return scv::cli::kExitBadInput;
        out_dir = v;
      } else if (a == "--set") {
        opt.sets.push_back(v);
      } else if (a == "--controllers") {
        controllers = v;
      } else if (a == "--scan-points") {
        const auto x = positive(v);
        if (!x || *x != std::floor(*x) || *x > 1000)
          return bad("--scan-points: expected an integer in [1, 1000], got '" + v + "'");
        opt.scan_points = static_cast<int>(*x);
      } else {
        const auto x = positive(v);
        if (!x) return bad(a + ": expected a number > 0, got '" + v + "'");
        if (a == "--max-amplitude") opt.max_amplitude_m = *x;
        if (a == "--resolution") opt.resolution_m = *x;
        if (a == "--settle-limit") opt.settle_limit_s = *x;
      }
    } else if (!a.empty() && a[0] != '-' && !scenario_path) {
      scenario_path = a;
    } else {
      return bad("unexpected argument '" + a + "'\n" + kUsage);
    }
  }
  if (!scenario_path) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }
  if (opt.resolution_m >= opt.max_amplitude_m) return bad("--resolution must be smaller than --max-amplitude");
  scv::hil::Scenario scenario;
  try {
    scenario = scv::hil::loadScenario(*scenario_path, opt.sets);
  } catch (const scv::common::ConfigError& e) {
    return bad(e.what());
  } catch (const std::invalid_argument& e) {
    return bad(*scenario_path + ": " + e.what());
  }
  if (controllers) {
    std::stringstream ss(*controllers);
    for (std::string c; std::getline(ss, c, ',');)
      if (!c.empty()) opt.controllers.push_back(c);
    if (opt.controllers.empty()) return bad("--controllers: no controller named in '" + *controllers + "'");
  } else {
    opt.controllers.push_back(scenario.controllerName());
  }
  if (opt.settle_limit_s && *opt.settle_limit_s > scenario.duration_s)
    return bad("--settle-limit: " + std::to_string(*opt.settle_limit_s) + " s is past the scenario's duration_s (" +
               std::to_string(scenario.duration_s) + " s)");
  const std::string dir = out_dir.value_or("runs/" + scenario.name + "-roa");
  scv::hil::RoaResult r;
  try {
    r = scv::hil::runRoa(*scenario_path, opt,
                         [&](const std::string& c, const std::string& d, const scv::hil::RoaProbe& p) {
                           if (!quiet)
                             std::cerr << "roa " << c << " " << d << " " << p.phase << " " << p.amplitude_m
                                       << " m: " << (p.pass ? "settles" : p.reason) << "\n";
                         });
  } catch (const scv::common::ConfigError& e) {
    return bad(e.what());
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    return bad(m.rfind("unknown controller", 0) == 0 ? "--controllers: " + m : *scenario_path + ": " + m);
  }
  std::filesystem::create_directories(dir);
  scv::common::writeJsonFile((std::filesystem::path(dir) / "roa.json").string(), scv::hil::roaToJson(r));
  const std::string md = scv::hil::roaMarkdown(r);
  std::ofstream((std::filesystem::path(dir) / "roa.md").string()) << md;
  std::cout << md << "\nroa " << scenario.name << ": results in " << dir << " (roa.json, roa.md)\n";
  return scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("roa", "the largest depth step each controller settles (scan + bisection, in-process)",
                     &runRoaCommand);
