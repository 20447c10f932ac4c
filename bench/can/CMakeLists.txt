# scv_can: the CAN side of the actuator gateway, a plain library (no DDS): DBC parser, signal codec
# with CRC-8, the fin-servo protocol, SocketCAN raw socket, the gateway link, candump log format,
# replay, and the fin-servo model. The SocketCAN headers come from linux-libc-dev (present even
# where the running kernel has no CAN).
add_library(scv_can STATIC
  src/dbc.cpp
  src/codec.cpp
  src/protocol.cpp
  src/candump_log.cpp
  src/socketcan.cpp
  src/replay.cpp
  src/gateway_link.cpp
  src/servo_model.cpp
  src/e2e.cpp)
target_include_directories(scv_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_can PUBLIC Eigen3::Eigen yaml-cpp)
