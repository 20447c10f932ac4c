# The bench's four service processes (binaries build/bin/scv-<name>), each a thin DDS adapter
# around the plain libraries, plus the shared service plumbing (services/common).
if(TARGET scv_dds AND TARGET scv_hil AND TARGET scv_control AND TARGET scv_model AND TARGET scv_faults)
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
  # `scvbench run` needs the services next to it.
  add_custom_target(scv_services DEPENDS scv-plant scv-sensor-emulator scv-mpc scv-actuator-gateway)
endif()

# The fin servo emulator on the CAN bus (written by the CAN issue).
if(TARGET scv_can AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fin-servo/CMakeLists.txt)
  add_subdirectory(fin-servo)
endif()
