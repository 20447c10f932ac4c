// scv-fin-servo: the fin servo emulator on the CAN bus (see fin_servo_service.hpp).
#include <csignal>
#include <iostream>
#include <string>
#include <vector>

#include "fin_servo_service.hpp"
#include "scv/can/gateway_link.hpp"

namespace {
volatile int g_stop = 0;
void onSignal(int) { g_stop = 1; }
}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  for (const auto& a : args)
    if (a == "--help" || a == "-h") {
      std::cout << scv::services::kFinServoUsage;
      return 0;
    }
  std::signal(SIGTERM, onSignal);
  std::signal(SIGINT, onSignal);
  try {
    scv::services::FinServoService servo(scv::services::parseFinServoArgs(args));
    return servo.Run(g_stop);
  } catch (const scv::can::CanConfigError& e) {
    std::cerr << "scv-fin-servo: " << e.what() << "\n" << scv::services::kFinServoUsage;
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "scv-fin-servo: " << e.what() << "\n";
    return 1;
  }
}
