// scv-mpc: the controller service (see mpc_service.hpp).
#include "mpc_service.hpp"

int main(int argc, char** argv) {
  return scv::services::serviceMain("mpc", argc, argv, [](const scv::services::ServiceContext& ctx) {
    scv::dds::ServiceNode node("mpc", ctx.args, ctx.args.mode == scv::dds::Mode::kRealtime, ctx.dataPeriods());
    scv::services::MpcService service(node, ctx);
    return service.Run();
  });
}
