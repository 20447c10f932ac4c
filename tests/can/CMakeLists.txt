# Host unit tests of scv_can (no CAN in the host kernel: the link runs on a fake socket here) and the
# qemu harness that runs the guest tests on vcan in a real Linux kernel.
scv_add_gtest(can_unit_tests
  SOURCES test_dbc.cpp test_codec.cpp test_protocol.cpp test_candump_log.cpp test_replay.cpp
          test_gateway_link.cpp test_servo_model.cpp
  LIBS scv_can
  LABELS unit can)
target_include_directories(can_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(guest)
