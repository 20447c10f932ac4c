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
  src/servo_model.cpp)
target_include_directories(scv_can PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_can PUBLIC Eigen3::Eigen yaml-cpp)

# The fin-servo emulator process (build/bin/scv-fin-servo). Built from services/fin-servo when the
# services component adds it, otherwise from here, so it exists whenever scv_can does.
set(_scv_services_add_servo OFF)
if("services" IN_LIST SCV_COMPONENTS AND EXISTS ${CMAKE_SOURCE_DIR}/services/CMakeLists.txt)
  file(READ ${CMAKE_SOURCE_DIR}/services/CMakeLists.txt _scv_services_cmake)
  string(FIND "${_scv_services_cmake}" "add_subdirectory(fin-servo)" _scv_pos)
  if(_scv_pos GREATER -1)
    set(_scv_services_add_servo ON)
  endif()
endif()
if(NOT _scv_services_add_servo)
  add_subdirectory(${CMAKE_SOURCE_DIR}/services/fin-servo ${CMAKE_BINARY_DIR}/services/fin-servo)
endif()
