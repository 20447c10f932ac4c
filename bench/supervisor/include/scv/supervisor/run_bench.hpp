#pragma once
// `scvbench run`: starts the four services on a domain of their own, drives the bench clock
// (lockstep or real time), records every topic to the run directory, watches the services
// (waitpid + DDS liveliness), stops them, and writes summary.json.
// The run is cut into start-up (startup.hpp), a driver of the clock (lockstep_driver.hpp or
// realtime_driver.hpp) with the recorder (recorder.hpp) and summary.json (summary.hpp); the
// run directory is described in bench_map.hpp.
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

namespace scv::supervisor {

struct RunOptions {
  std::string scenario;             // scenario YAML
  std::vector<std::string> sets;    // --set key=value, in order
  std::optional<std::string> mode;  // --mode (applied as the last --set mode=...)
  std::optional<int> domain;        // --domain (else bench.domain, else a free id)
  std::string out_dir;              // --out; empty: runs/<name>-<UTC time>
  std::string bin_dir;              // where scv-plant etc. are
  std::string qos;                  // QoS XML; empty: defaultQosFile()
  std::string placement;            // --placement FILE (service -> host); empty: every service here
  bool progress = true;             // progress line on stderr
  // `scvbench up`: real time until SIGINT/SIGTERM (or the scenario's duration), which then is a
  // normal end (exit 0); the live state file (scv/supervisor/live_bench.hpp) names the bench meanwhile.
  bool until_stopped = false;
};

struct RunResult {
  int exit_code = 1;  // 0 completed, 1 failed (service died, timeout, interrupted), 2 bad input
  std::string out_dir;
  std::string error;  // why it did not complete (empty when exit_code == 0)
  long ticks_done = 0;
  double wall_s = 0.0;       // whole run, start-up and shutdown included
  double loop_wall_s = 0.0;  // the clocked part only (first tick to last)
};

// Where the service binaries are: the directory of the running executable (scvbench and the
// services all land in build/bin).
std::string serviceBinDir();

// Never throws for run-time failures: they become exit codes with `error` set (and printed to log).
RunResult runBench(const RunOptions& opt, std::ostream& log);

}  // namespace scv::supervisor
