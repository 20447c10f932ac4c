#include "scv/control/controller.hpp"

namespace scv::control {

// These names appear in summary.json (controller_status) and in the recordings' documentation.
const char* toString(ControllerStatus s) {
  switch (s) {
    case ControllerStatus::kOk:
      return "ok";
    case ControllerStatus::kFallback:
      return "fallback";
    case ControllerStatus::kInfeasible:
      return "infeasible";
    case ControllerStatus::kTimeout:
      return "timeout";
    case ControllerStatus::kInvalidInput:
      return "invalid_input";
    case ControllerStatus::kNotReady:
      return "not_ready";
    case ControllerStatus::kRelaxed:
      return "relaxed";
    case ControllerStatus::kClipped:
      return "clipped";
  }
  return "unknown";
}

}  // namespace scv::control
