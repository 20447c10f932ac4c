#pragma once
// Argument parsing and validation for `scvbench inject` and `scvbench clear`, as library functions
// so that the DDS side only has to publish the FaultCommand they produce.
//
//   scvbench inject KIND --target T [--for S] [--at S] [--id ID] [NAME=VALUE | --NAME VALUE]...
//   scvbench clear [ID]          (no ID: clear every fault)
#include <string>
#include <vector>

#include "scv/faults/fault_schedule.hpp"

namespace scv::faults {

// Throws FaultError (unknown kind/target/parameter with the valid ones listed, a missing or
// malformed value). default_id is used when --id is not given.
FaultCommand parseInjectArgs(const std::vector<std::string>& args, const std::string& default_id);
FaultCommand parseClearArgs(const std::vector<std::string>& args);
bool wantsHelp(const std::vector<std::string>& args);  // -h / --help anywhere
std::string injectUsage();                             // every kind with its targets and parameters
std::string clearUsage();

}  // namespace scv::faults
