#include "scv/faults/fault_cli.hpp"

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace scv::faults {
namespace {

double number(const std::string& field, const std::string& what, const std::string& s) {
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || errno != 0 || end != s.c_str() + s.size())
    throw FaultError(field, what + " must be a number, got '" + s + "'");
  return v;
}

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace

bool wantsHelp(const std::vector<std::string>& args) {
  for (const auto& a : args)
    if (a == "-h" || a == "--help") return true;
  return false;
}

FaultCommand parseInjectArgs(const std::vector<std::string>& args, const std::string& default_id) {
  FaultCommand cmd;
  cmd.action = FaultCommand::Action::kInject;
  FaultSpec& s = cmd.spec;
  s.id = default_id;
  s.start_s = 0.0;
  bool have_target = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&](const std::string& opt) -> std::string {
      if (i + 1 >= args.size()) throw FaultError(opt, "option " + opt + " needs a value");
      return args[++i];
    };
    std::string name, val;
    bool is_param = false;
    if (a.rfind("--", 0) == 0) {
      const auto eq = a.find('=');
      const std::string opt = a.substr(0, eq);
      auto get = [&] { return eq == std::string::npos ? value(opt) : a.substr(eq + 1); };
      if (opt == "--target") {
        s.target = get();
        have_target = true;
      } else if (opt == "--for") {
        s.duration_s = number("duration_s", "--for", get());
      } else if (opt == "--at") {
        s.start_s = number("start_s", "--at", get());
      } else if (opt == "--id") {
        s.id = get();
      } else {
        name = opt.substr(2);
        val = get();
        is_param = true;
      }
    } else if (a.find('=') != std::string::npos) {
      name = a.substr(0, a.find('='));
      val = a.substr(a.find('=') + 1);
      is_param = true;
    } else if (s.kind.empty()) {
      s.kind = a;
    } else {
      throw FaultError("kind", "unexpected argument '" + a + "' (the kind is already '" + s.kind +
                                   "'; parameters are NAME=VALUE or --NAME VALUE)");
    }
    if (is_param) {
      if (name.empty()) throw FaultError("params", "empty parameter name in '" + a + "'");
      s.params[name] = number("params." + name, "parameter " + name, val);
    }
  }
  if (s.kind.empty()) throw FaultError("kind", "missing fault kind; valid kinds: " + joinNames(kindNames()));
  if (!have_target) {
    // Name the valid targets of the kind if it is known.
    std::string hint;
    if (const KindSpec* k = findKind(s.kind)) hint = "; valid targets for " + k->name + ": " + joinNames(k->targets);
    throw FaultError("target", "missing --target" + hint);
  }
  s = normalizeFault(s);  // throws with the valid kinds/targets/parameters listed
  return cmd;
}

FaultCommand parseClearArgs(const std::vector<std::string>& args) {
  FaultCommand cmd;
  cmd.action = FaultCommand::Action::kClear;
  if (args.size() > 1) throw FaultError("id", "scvbench clear takes at most one fault id");
  if (!args.empty()) {
    if (args[0].rfind("-", 0) == 0) throw FaultError("id", "unknown option '" + args[0] + "'");
    cmd.spec.id = args[0];
  }
  return cmd;
}

std::string injectUsage() {
  std::ostringstream os;
  os << "usage: scvbench inject KIND --target T [--for S] [--at S] [--id ID] [NAME=VALUE | --NAME VALUE]...\n"
        "  Injects a fault into the running bench (started with `scvbench up`). It starts when the\n"
        "  services receive it (or at bench time --at S if later) and lasts --for S seconds, or until\n"
        "  `scvbench clear ID`. KIND may be given without its class when the target makes it unique\n"
        "  (e.g. `stuck --target fin`).\n\nkinds:\n";
  for (const auto& k : faultKinds()) {
    os << "  " << k.name << "  --target " << joinNames(k.targets) << "\n      " << k.description << "\n";
    for (const auto& p : k.params) {
      os << "      " << p.name << " [" << p.unit << "] ";
      os << (p.default_value ? "default " + fmt(*p.default_value) : std::string("optional"));
      os << ", range [" << fmt(p.min) << ", " << fmt(p.max) << "]: " << p.description << "\n";
    }
  }
  return os.str();
}

std::string clearUsage() {
  return "usage: scvbench clear [ID]\n"
         "  Clears the fault ID (as printed by `scvbench inject`), or every active fault without ID.\n";
}

}  // namespace scv::faults
