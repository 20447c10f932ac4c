// scvbench up SCENARIO.yaml [--set key=value ...] [--out DIR] [--domain N] [--max-s S] [--placement FILE]
// Starts the bench in real time and keeps it up until SIGINT/SIGTERM or `scvbench down`, so that
// `scvbench inject` / `scvbench clear` can act on it (docs/faults.md, "Live injection").
#include <iostream>

#include "command.hpp"
#include "scv/supervisor/live_bench.hpp"
#include "scv/supervisor/run_bench.hpp"

namespace {

const char* kUsage =
    "usage: scvbench up SCENARIO.yaml [--set key=value ...] [--out DIR] [--domain N] [--max-s S] [--placement FILE]\n"
    "  Runs the scenario in real time through the four DDS services until stopped (Ctrl-C, SIGTERM or\n"
    "  'scvbench down') or --max-s seconds of bench time (default 3600: the recorder keeps the run in\n"
    "  memory), writing the bench's domain and run directory to the state file that 'scvbench inject'\n"
    "  and 'scvbench clear' read. The scenario's duration_s is replaced by --max-s; its faults: list\n"
    "  is scheduled as usual.\n"
    "exit: 0 stopped, 1 a service failed, 2 bad input\n";

int upCommand(const std::vector<std::string>& args) {
  scv::supervisor::RunOptions opt;
  opt.bin_dir = scv::supervisor::serviceBinDir();
  opt.until_stopped = true;
  opt.progress = false;
  std::string max_s = "3600";
  std::vector<std::string> user_sets;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> const std::string* {
      if (i + 1 >= args.size()) {
        std::cerr << "scvbench up: " << a << " needs a value\n" << kUsage;
        return nullptr;
      }
      return &args[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      return scv::cli::kExitOk;
    } else if (a == "--set" || a == "--out" || a == "--domain" || a == "--max-s" || a == "--placement") {
      auto v = value();
      if (!v) return scv::cli::kExitBadInput;
      if (a == "--set") user_sets.push_back(*v);
      if (a == "--out" && scv::cli::emptyOutDir("up", *v)) return scv::cli::kExitBadInput;
      if (a == "--out") opt.out_dir = *v;
      if (a == "--max-s") max_s = *v;
      if (a == "--placement") opt.placement = *v;
      if (a == "--domain") {
        try {
          size_t pos = 0;
          opt.domain = std::stoi(*v, &pos);
          if (pos != v->size()) throw std::invalid_argument(*v);
        } catch (const std::exception&) {
          std::cerr << "scvbench up: --domain needs an integer, got '" << *v << "'\n";
          return scv::cli::kExitBadInput;
        }
      }
    } else if (!a.empty() && a[0] == '-') {
      std::cerr << "scvbench up: unknown option '" << a << "'\n" << kUsage;
      return scv::cli::kExitBadInput;
    } else if (opt.scenario.empty()) {
      opt.scenario = a;
    } else {
      std::cerr << "scvbench up: more than one scenario given\n";
      return scv::cli::kExitBadInput;
    }
  }
  if (opt.scenario.empty()) {
    std::cerr << kUsage;
    return scv::cli::kExitBadInput;
  }
  try {
    scv::supervisor::readLiveState();
    std::cerr << "scvbench up: a bench is already up (" << scv::supervisor::liveStatePath()
              << "); stop it with 'scvbench down' first\n";
    return scv::cli::kExitFailed;
  } catch (const std::runtime_error&) {
    // none up: fine
  }
  // ours first, so that the user's --set can still override them (the scenario's duration_s is
  // the upper bound of the run; the validator checks --max-s like any duration_s)
  opt.sets = {"duration_s=" + max_s};
  opt.sets.insert(opt.sets.end(), user_sets.begin(), user_sets.end());
  opt.mode = "realtime";
  return scv::supervisor::runBench(opt, std::cerr).exit_code;
}

}  // namespace

SCV_REGISTER_COMMAND("up", "starts the bench in real time and keeps it up until stopped (live faults)", &upCommand);
