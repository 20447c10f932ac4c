// scvbench: the one command users drive the bench with. Subcommands live in their own files.
#include <iostream>

#include "command.hpp"

namespace scv::cli {
std::map<std::string, Command>& commandRegistry() {
  static std::map<std::string, Command> registry;
  return registry;
}
}  // namespace scv::cli

namespace {
void usage(std::ostream& os) {
  os << "usage: scvbench <command> [args...]\n\ncommands:\n";
  for (const auto& [name, cmd] : scv::cli::commandRegistry()) os << "  " << name << "  " << cmd.summary << "\n";
  os << "\n'scvbench <command> --help' for a command's options.\n";
}
}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(std::cerr);
    return scv::cli::kExitBadInput;
  }
  const std::string name = argv[1];
  if (name == "help" || name == "--help" || name == "-h") {
    usage(std::cout);
    return scv::cli::kExitOk;
  }
  auto& reg = scv::cli::commandRegistry();
  auto it = reg.find(name);
  if (it == reg.end()) {
    std::cerr << "scvbench: unknown command '" << name << "'\n";
    usage(std::cerr);
    return scv::cli::kExitBadInput;
  }
  std::vector<std::string> args(argv + 2, argv + argc);
  try {
    return it->second.run(args);
  } catch (const std::exception& e) {
    std::cerr << "scvbench " << name << ": " << e.what() << "\n";
    return scv::cli::kExitFailed;
  }
}
