// The controller factory: one entry per controller name. The LMI controllers ("lmi-fcv",
// "lmi-ordinary", "sfc") are added here by their authors; a new name is also listed in
// controllerNames() (controller_config.cpp), which scenarios are checked against.
#include <functional>
#include <stdexcept>
#include <utility>

#include "scv/control/baseline.hpp"
#include "scv/control/controller.hpp"
#include "scv/control/lmi_controller.hpp"
#include "scv/control/lmpc.hpp"
#include "scv/control/nmpc.hpp"

namespace scv::control {
namespace {

using Builder = std::function<std::unique_ptr<Controller>(const YAML::Node& mpc, const ControllerContext& ctx,
                                                          const ControllerOptions& options)>;

// The mpc: section was validated with its file name by loadScenario; a node handed in directly
// (tests, tools) is reported under this pseudo-file.
constexpr const char* kMpcSource = "<mpc section>";

const std::vector<std::pair<std::string, Builder>>& builders() {
  // The paper's LMI controllers (lmi_controller.hpp): mpc.horizon and mpc.lmi.* (docs/controller.md).
  // Their solve budget mpc.lmi.time_budget_ms is wall clock: off in virtual time.
  auto lmi = [](LmiController::Kind kind) {
    return [kind](const YAML::Node& mpc, const ControllerContext& ctx,
                  const ControllerOptions& options) -> std::unique_ptr<Controller> {
      LmiControllerConfig cfg = parseLmiControllerConfig(mpc, kMpcSource);
      if (options.virtual_time) cfg.time_budget_ms = 0.0;
      return std::make_unique<LmiController>(kind, ctx, cfg);
    };
  };
  static const std::vector<std::pair<std::string, Builder>> table = {
      {"baseline",
       // no budget: the same fixed computation in real and virtual time
       [](const YAML::Node& mpc, const ControllerContext& ctx,
          const ControllerOptions&) -> std::unique_ptr<Controller> {
         return std::make_unique<BaselineController>(ctx, parseBaselineConfig(mpc, kMpcSource));
       }},
      {"lmi-fcv", lmi(LmiController::Kind::kFcv)},
      {"lmi-ordinary", lmi(LmiController::Kind::kOrdinary)},
      {"sfc", lmi(LmiController::Kind::kSfc)},
      // the constrained linear MPC (lmpc.hpp); mpc.lmpc.time_budget_ms is wall clock: off in virtual time
      {"lmpc",
       [](const YAML::Node& mpc, const ControllerContext& ctx,
          const ControllerOptions& options) -> std::unique_ptr<Controller> {
         LmpcConfig cfg = parseLmpcConfig(mpc, kMpcSource);
         if (options.virtual_time) cfg.time_budget_ms = 0.0;
         return std::make_unique<LmpcController>(ctx, cfg);
       }},
      // the nonlinear MPC (nmpc.hpp), Ipopt on the plant's own delay model; its fallback is the sfc law
      // (mpc.lmi.*). mpc.nmpc.time_budget_ms is wall clock: off in virtual time
      {"nmpc",
       [](const YAML::Node& mpc, const ControllerContext& ctx,
          const ControllerOptions& options) -> std::unique_ptr<Controller> {
         NmpcConfig cfg = parseNmpcConfig(mpc, kMpcSource);
         if (options.virtual_time) cfg.time_budget_ms = 0.0;
         LmiControllerConfig fallback = parseLmiControllerConfig(mpc, kMpcSource);
         fallback.time_budget_ms = 0.0;
         return std::make_unique<NmpcController>(ctx, cfg, fallback);
       }},
  };
  return table;
}

}  // namespace

std::unique_ptr<Controller> makeController(const std::string& name, const YAML::Node& mpc, const ControllerContext& ctx,
                                           const ControllerOptions& options) {
  for (const auto& [n, builder] : builders())
    if (n == name) return builder(mpc, ctx, options);
  std::string valid;
  for (const auto& n : controllerNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown controller '" + name + "' (valid: " + valid + ")");
}

}  // namespace scv::control
