# The bench's service processes (binaries build/bin/scv-<name>): the four DDS services, each a thin
# adapter around the tick classes of scv_hil, the shared service plumbing (services/common), and,
# with the CAN library, the gateway's CAN actuator and the fin servo emulator on the bus. This file
# is the only place where CAN is wired into the bench.
add_library(scv_service_common STATIC common/service_setup.cpp common/service_faults.cpp)
target_include_directories(scv_service_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scv_service_common PUBLIC scv_dds scv_hil scv_control scv_model scv_faults scv_common)
target_compile_definitions(scv_service_common PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

add_executable(scv-plant plant/main.cpp plant/plant_service.cpp)
add_executable(scv-sensor-emulator sensor-emulator/main.cpp sensor-emulator/sensor_service.cpp)
add_executable(scv-mpc mpc/main.cpp mpc/mpc_service.cpp)
add_executable(scv-actuator-gateway actuator-gateway/main.cpp actuator-gateway/gateway_service.cpp)
foreach(svc scv-plant scv-sensor-emulator scv-mpc scv-actuator-gateway)
  target_link_libraries(${svc} PRIVATE scv_service_common)
endforeach()

if(TARGET scv_can)
  target_sources(scv-actuator-gateway PRIVATE actuator-gateway/can_actuator.cpp)
  target_link_libraries(scv-actuator-gateway PRIVATE scv_can)
  target_compile_definitions(scv-actuator-gateway PRIVATE SCV_CAN_SOURCE_DIR="${SCV_SOURCE_DIR}")
  add_subdirectory(fin-servo)
else()
  target_sources(scv-actuator-gateway PRIVATE actuator-gateway/no_can_actuator.cpp)
endif()

# `scvbench run` needs the services next to it.
add_custom_target(scv_services DEPENDS scv-plant scv-sensor-emulator scv-mpc scv-actuator-gateway)
