// scv-actuator-gateway: the actuator service (see gateway_service.hpp).
#include "gateway_service.hpp"

int main(int argc, char** argv) {
  return scv::services::serviceMain("actuator-gateway", argc, argv, [](const scv::services::ServiceContext& ctx) {
    scv::dds::ServiceNode node("actuator-gateway", ctx.args, ctx.args.mode == scv::dds::Mode::kRealtime,
                               ctx.dataPeriods());
    scv::services::ActuatorGatewayService service(node, ctx);
    return service.Run();
  });
}
