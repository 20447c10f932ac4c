# scv-fin-servo: the fin servo emulator on the CAN bus (stands in for the actuator hardware).
add_executable(scv-fin-servo main.cpp)
target_link_libraries(scv-fin-servo PRIVATE scv_can yaml-cpp)
target_compile_definitions(scv-fin-servo PRIVATE SCV_SOURCE_DIR="${SCV_SOURCE_DIR}")

# CAN (wired by the CAN issue): the actuator gateway calls scv::can::GatewayCanLink when can.enabled
# (services/actuator-gateway/gateway_service.cpp, #ifdef SCV_WITH_CAN). Linked from here, where the
# gateway target already exists, so services/CMakeLists.txt needs no CAN-specific edit.
if(TARGET scv-actuator-gateway)
  target_link_libraries(scv-actuator-gateway PRIVATE scv_can)
  target_compile_definitions(scv-actuator-gateway PRIVATE SCV_WITH_CAN=1 SCV_CAN_SOURCE_DIR="${SCV_SOURCE_DIR}")
endif()
