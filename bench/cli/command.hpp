#pragma once
// scvbench subcommands register themselves here; one file per subcommand (bench/cli/<component>_<name>.cpp),
// compiled in only when its component's library is built.
#include <functional>
#include <iostream>
#include <map>
#include <string>
#include <vector>

namespace scv::cli {

// Exit codes shared by every subcommand (users' scripts depend on them).
constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;    // the run/command failed (e.g. a service died)
constexpr int kExitBadInput = 2;  // bad arguments, config, scenario or input file

// `--out ''` is refused rather than read as "no --out" (which would write into runs/).
// Prints the message and returns true when `dir` is empty.
inline bool emptyOutDir(const char* command, const std::string& dir) {
  if (!dir.empty()) return false;
  std::cerr << "scvbench " << command << ": --out needs a directory, got ''\n";
  return true;
}

// Exit-2 message naming the option when `text` is not an integer in [lo, hi].
inline bool parseIntOption(const char* command, const std::string& option, const std::string& text, int lo, int hi,
                           int& out) {
  try {
    size_t pos = 0;
    out = std::stoi(text, &pos);
    if (pos == text.size() && out >= lo && out <= hi) return true;
  } catch (const std::exception&) {
  }
  std::cerr << "scvbench " << command << ": " << option << " needs an integer in " << lo << ".." << hi << ", got '"
            << text << "'\n";
  return false;
}

struct Command {
  std::string summary;                                           // one line for `scvbench help`
  std::function<int(const std::vector<std::string>& args)> run;  // args after the subcommand name
};

std::map<std::string, Command>& commandRegistry();

struct CommandRegistrar {
  CommandRegistrar(const std::string& name, Command cmd) { commandRegistry()[name] = std::move(cmd); }
};

}  // namespace scv::cli

#define SCV_CLI_CONCAT2(a, b) a##b
#define SCV_CLI_CONCAT(a, b) SCV_CLI_CONCAT2(a, b)
// SCV_REGISTER_COMMAND("simulate", "runs the plant open loop", &runSimulate);
#define SCV_REGISTER_COMMAND(name, summary, fn) \
  static ::scv::cli::CommandRegistrar SCV_CLI_CONCAT(scv_cmd_, __LINE__)(name, ::scv::cli::Command{summary, fn})
