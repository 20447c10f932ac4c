// scvbench down: stops the bench started by `scvbench up` (SIGTERM to it; it stops its services,
// writes summary.json and removes the state file) and waits for it to end. Only a state file of
// the user's naming a live supervisor of the bench is acted on (scv/supervisor/live_bench.hpp).
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "command.hpp"
#include "scv/supervisor/live_bench.hpp"

namespace {

// Alive and not a zombie (a zombie has ended; its parent has not reaped it yet).
bool running(pid_t pid) {
  if (::kill(pid, 0) != 0) return false;
  std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str().find(") Z ") == std::string::npos;
}

int downCommand(const std::vector<std::string>& args) {
  if (!args.empty()) {
    std::cerr << "usage: scvbench down   (stops the bench started by 'scvbench up')\n";
    return (args[0] == "--help" || args[0] == "-h") ? scv::cli::kExitOk : scv::cli::kExitBadInput;
  }
  scv::supervisor::LiveBenchState s;
  try {
    s = scv::supervisor::readLiveState();
  } catch (const std::runtime_error& e) {
    std::cerr << "scvbench down: " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
  std::ostringstream err;
  if (!scv::supervisor::signalLiveBench(s, err)) {
    std::cerr << "scvbench down: " << err.str() << "\n";
    return scv::cli::kExitFailed;
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (running(s.pid) && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  if (running(s.pid)) {
    std::cerr << "scvbench down: process " << s.pid << " did not stop within 20 s\n";
    return scv::cli::kExitFailed;
  }
  std::cout << s.run_dir << "\n";
  return scv::cli::kExitOk;
}

}  // namespace

SCV_REGISTER_COMMAND("down", "stops the bench started by scvbench up", &downCommand);
