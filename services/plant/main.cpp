// scv-plant: the vehicle model service (see plant_service.hpp).
#include "plant_service.hpp"

int main(int argc, char** argv) {
  return scv::services::serviceMain("plant", argc, argv, [](const scv::services::ServiceContext& ctx) {
    scv::dds::ServiceNode node("plant", ctx.args, /*follows_clock=*/true, ctx.dataPeriods());
    scv::services::PlantService service(node, ctx);
    return service.Run();
  });
}
