// scvbench security: the bench's DDS Security keystore (docs/security.md). `init DIR` writes a new
// one (bench CA, governance, per identity a key, a certificate and permissions, all signed by the
// CA); `check DIR [IDENTITY...]` checks it as a run does before anything starts.
#include <algorithm>
#include <iostream>
#include <string>
#include <vector>

#include "command.hpp"
#include "scv/supervisor/security.hpp"

namespace {

void usage(std::ostream& os) {
  os << "usage: scvbench security init DIR [--valid-days N]\n"
        "       scvbench security check DIR [IDENTITY ...]\n"
        "  init: a new keystore in DIR (absent or empty): the bench CA, the signed governance and,\n"
        "        for each identity (";
  std::string list;
  for (const auto& id : scv::supervisor::securityIdentities()) list += (list.empty() ? "" : ", ") + id;
  os << list
     << "),\n"
        "        a key, a certificate and signed permissions; valid N days from now (default 365)\n"
        "  check: the CA, the governance and each identity's files (default: every identity) are\n"
        "        readable, valid now, issued and signed by DIR's CA and unmodified since\n"
        "  a bench uses a keystore with bench.security.dir (--set bench.security.dir=DIR)\n";
}

int securityCommand(const std::vector<std::string>& args) {
  if (args.size() == 1 && (args[0] == "--help" || args[0] == "-h")) {
    usage(std::cout);
    return scv::cli::kExitOk;
  }
  if (args.size() < 2 || (args[0] != "init" && args[0] != "check")) {
    usage(std::cerr);
    return scv::cli::kExitBadInput;
  }
  const std::string dir = args[1];
  try {
    if (args[0] == "init") {
      int days = 365;
      for (size_t i = 2; i < args.size(); ++i) {
        if (args[i] != "--valid-days" || i + 1 >= args.size()) {
          std::cerr << "scvbench security init: unknown option '" << args[i] << "'\n";
          usage(std::cerr);
          return scv::cli::kExitBadInput;
        }
        const std::string v = args[++i];
        if (v.empty() || v.size() > 6 || v.find_first_not_of("0123456789") != std::string::npos) {
          std::cerr << "scvbench security init: --valid-days must be a whole number of days >= 1, got '" << v << "'\n";
          return scv::cli::kExitBadInput;
        }
        days = std::stoi(v);
      }
      scv::supervisor::initKeystore(dir, days);
      std::cout << dir << "\n";
      return scv::cli::kExitOk;
    }
    std::vector<std::string> ids(args.begin() + 2, args.end());
    const auto known = scv::supervisor::securityIdentities();
    for (const auto& id : ids)
      if (std::find(known.begin(), known.end(), id) == known.end()) {
        std::cerr << "scvbench security check: unknown identity '" << id << "'\n";
        return scv::cli::kExitBadInput;
      }
    scv::supervisor::checkKeystore(dir, ids.empty() ? known : ids);
    std::cout << dir << ": ok\n";
    return scv::cli::kExitOk;
  } catch (const std::invalid_argument& e) {
    std::cerr << "scvbench security " << args[0] << ": " << e.what() << "\n";
    return scv::cli::kExitBadInput;
  } catch (const scv::supervisor::SecurityError& e) {
    std::cerr << "scvbench security " << args[0] << ": " << e.what() << "\n";
    return args[0] == "check" ? scv::cli::kExitBadInput : scv::cli::kExitFailed;
  }
}

}  // namespace

SCV_REGISTER_COMMAND("security", "DDS Security keystore: init DIR (CA, identities, permissions), check DIR",
                     &securityCommand);
