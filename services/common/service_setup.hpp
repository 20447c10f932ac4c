#pragma once
// What the four service processes share beyond the DDS plumbing (scv/dds/service_node.hpp): the
// scenario they run, the models built from it exactly as scv::hil::InProcessLoop builds them (so a
// lockstep DDS run reproduces it bit for bit), the test-only crash switch, and main().
#include <functional>
#include <memory>
#include <string>

#include "scv/control/controller.hpp"
#include "scv/dds/service_node.hpp"
#include "scv/hil/bench_settings.hpp"
#include "scv/hil/inprocess_loop.hpp"
#include "scv/hil/scenario.hpp"

namespace scv::services {

// The vehicle parameters come resolved with the scenario (Scenario::vehicle_params) and the
// controller's design context from scv::hil::controllerContext(), exactly as InProcessLoop uses them.
// The trim deflections the actuators start at (u_trim of the discrete model).
scv::model::Vec2 trimInput(const scv::hil::Scenario& s);

// TEST ONLY (bench.test_crash): SIGKILLs this process when `service` reaches tick `at_tick`, to
// exercise the supervisor's crash handling. No-op when the switch names another service.
class CrashSwitch {
 public:
  CrashSwitch(const scv::hil::BenchSettings& b, const std::string& service);
  void atTick(long tick) const;

 private:
  long at_ = -1;
};

struct ServiceContext {
  scv::dds::ServiceArgs args;
  scv::hil::Scenario scenario;
  scv::hil::BenchSettings bench;
  // The scenario's publishing periods (the data topics' DEADLINE follows them).
  scv::dds::DataPeriods dataPeriods() const { return {scenario.tickPeriod(), scenario.control_period_s}; }
};

// main() of every service: parses the command line, loads the resolved scenario, installs the
// SIGTERM/SIGINT handlers and runs `body`. Exit codes: 0 clean stop, 1 failure, 2 bad input.
int serviceMain(const char* name, int argc, char** argv, const std::function<int(const ServiceContext&)>& body);

}  // namespace scv::services
