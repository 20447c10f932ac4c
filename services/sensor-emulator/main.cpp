// scv-sensor-emulator: the sensor emulation service (see sensor_service.hpp).
#include "sensor_service.hpp"

int main(int argc, char** argv) {
  return scv::services::serviceMain("sensor-emulator", argc, argv, [](const scv::services::ServiceContext& ctx) {
    scv::dds::ServiceNode node("sensor-emulator", ctx.args, ctx.args.mode == scv::dds::Mode::kRealtime,
                               ctx.dataPeriods());
    scv::services::SensorEmulatorService service(node, ctx);
    return service.Run();
  });
}
