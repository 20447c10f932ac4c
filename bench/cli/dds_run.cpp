// scvbench run SCENARIO.yaml [--out DIR] [--mode lockstep|realtime] [--set key=value ...]
//                            [--domain N] [--placement FILE] [--quiet]
// Runs the scenario end to end through the four DDS services (see docs/architecture.md).
#include <unistd.h>

#include <iostream>

#include "command.hpp"
#include "scv/supervisor/run_bench.hpp"

namespace {

const char* kUsage =
    "usage: scvbench run SCENARIO.yaml [--out DIR] [--mode lockstep|realtime] [--set key=value ...]\n"
    "                    [--domain N] [--placement FILE] [--quiet]\n"
    "  Starts scv-plant, scv-sensor-emulator, scv-mpc and scv-actuator-gateway on a DDS domain of\n"
    "  their own, records every topic to DIR (one CSV per topic) and writes DIR/summary.json.\n"
    "  --out DIR     run directory (default runs/<scenario>-<UTC time>): new, empty, or an earlier\n"
    "                run's (its *.csv, logs/*.log, can.log, summary.json, scenario.resolved.yaml\n"
    "                are removed first; other files are kept); any other directory is refused\n"
    "  --mode M      lockstep (deterministic, as fast as possible) or realtime (125 Hz wall clock)\n"
    "  --set k=v     override a scenario key (repeatable), e.g. --set reference.amplitude_m=0.5\n"
    "  --domain N    DDS domain id 0..232 (default: a free one of 1..99, claimed by a lock in /tmp)\n"
    "  --placement F which host each service runs on and how to reach it (ssh); see docs/deploy.md\n"
    "                (default: every service on this host)\n"
    "  --quiet       no progress line\n"
    "exit: 0 completed, 1 a service failed / timeout / interrupted, 2 bad input\n";

int runCommand(const std::vector<std::string>& args) {
  scv::supervisor::RunOptions opt;
  opt.bin_dir = scv::supervisor::serviceBinDir();
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string* {
      if (i + 1 >= args.size()) {
        std::cerr << "scvbench run: " << a << " needs a value\n" << kUsage;
        return nullptr;
      }
      return &args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    } else if (a == "--out") {
      auto v = value();
      if (!v || scv::cli::emptyOutDir("run", *v)) return scv::cli::kExitBadInput;
      opt.out_dir = *v;
    } else if (a == "--mode") {
      auto v = value();
      if (!v) return scv::cli::kExitBadInput;
      if (*v != "lockstep" && *v != "realtime") {
        std::cerr << "scvbench run: --mode must be lockstep or realtime, got '" << *v << "'\n";
        return scv::cli::kExitBadInput;
      }
      opt.mode = *v;
    } else if (a == "--set") {
      auto v = value();
      if (!v) return scv::cli::kExitBadInput;
      opt.sets.push_back(*v);
    } else if (a == "--domain") {
      auto v = value();
      if (!v) return scv::cli::kExitBadInput;
      try {
        size_t pos = 0;
        int d = std::stoi(*v, &pos);
        if (pos != v->size()) throw std::invalid_argument(*v);
        opt.domain = d;
      } catch (const std::exception&) {
        std::cerr << "scvbench run: --domain needs an integer, got '" << *v << "'\n";
        return scv::cli::kExitBadInput;
      }
    } else if (a == "--placement") {
      auto v = value();
      if (!v) return scv::cli::kExitBadInput;
      opt.placement = *v;
    } else if (a == "--quiet") {
      opt.progress = false;
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "scvbench run: unknown option '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    } else if (opt.scenario.empty()) {
      opt.scenario = a;
    } else {
      std::cerr << "scvbench run: more than one scenario given ('" << opt.scenario << "', '" << a << "')\n";
      return scv::cli::kExitBadInput;
    }
  }
  if (opt.scenario.empty()) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }
  if (!isatty(STDERR_FILENO)) opt.progress = false;
  return scv::supervisor::runBench(opt, std::cerr).exit_code;
}

}  // namespace

SCV_REGISTER_COMMAND("run", "runs a scenario end to end through the four DDS services", &runCommand);
