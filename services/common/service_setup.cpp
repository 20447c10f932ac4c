#include "service_setup.hpp"

#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <iostream>

#include "scv/common/config.hpp"

namespace scv::services {

scv::model::Vec2 trimInput(const scv::hil::Scenario& s) { return scv::hil::controllerContext(s).model.u_trim; }

CrashSwitch::CrashSwitch(const scv::hil::BenchSettings& b, const std::string& service) {
  if (b.test_crash_service == service) at_ = b.test_crash_at_tick;
}

void CrashSwitch::atTick(long tick) const {
  if (at_ >= 0 && tick == at_) {
    std::cerr << "bench.test_crash: crashing at tick " << tick << "\n" << std::flush;
    ::kill(::getpid(), SIGKILL);
  }
}

int serviceMain(const char* name, int argc, char** argv, const std::function<int(const ServiceContext&)>& body) {
  scv::dds::installShutdownHandlers();
  ServiceContext ctx;
  try {
    ctx.args = scv::dds::parseServiceArgs(argc, argv);
    ctx.scenario = scv::hil::loadScenario(ctx.args.scenario);
    ctx.bench = scv::hil::readBenchSettings(ctx.scenario);
  } catch (const scv::common::ConfigError& e) {
    std::cerr << "scv-" << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "scv-" << name << ": " << e.what() << "\n"
              << "usage: scv-" << name
              << " --scenario FILE --domain N [--mode lockstep|realtime] [--run-dir DIR] [--qos FILE]\n";
    return 2;
  }
  // Real time: the scheduling this process inherited from the supervisor (bench.realtime_priority),
  // in its log; a service started by hand for a real-time bench that asks for SCHED_FIFO says so.
  if (ctx.args.mode == scv::dds::Mode::kRealtime) {
    sched_param p{};
    const bool fifo = ::sched_getscheduler(0) == SCHED_FIFO && ::sched_getparam(0, &p) == 0;
    std::cerr << "scv-" << name << ": scheduling "
              << (fifo ? "SCHED_FIFO priority " + std::to_string(p.sched_priority) : std::string("SCHED_OTHER"))
              << "\n";
    if (ctx.bench.realtime_priority > 0 && (!fifo || p.sched_priority != ctx.bench.realtime_priority))
      std::cerr << "scv-" << name << ": warning: bench.realtime_priority is " << ctx.bench.realtime_priority
                << " but this process did not inherit it (started outside scvbench?)\n";
  }
  try {
    return body(ctx);
  } catch (const scv::common::ConfigError& e) {
    std::cerr << "scv-" << name << ": " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "scv-" << name << ": " << e.what() << "\n";
    return 1;
  }
}

}  // namespace scv::services
