# Host unit tests of scv_can (no CAN in the host kernel: the link runs on a fake socket here) and the
# qemu harness that runs the guest tests on vcan in a real Linux kernel.
scv_add_gtest(can_unit_tests
  SOURCES test_dbc.cpp test_codec.cpp test_protocol.cpp test_candump_log.cpp test_replay.cpp
          test_gateway_link.cpp test_servo_model.cpp
  LIBS scv_can
  LABELS unit can)
target_include_directories(can_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(guest)

# Per-frame costs of the library (not a test): build/bin/can_benchmarks, figures in docs/performance.md.
add_executable(can_benchmarks bench_can.cpp)
target_include_directories(can_benchmarks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(can_benchmarks PRIVATE scv_can benchmark::benchmark)
target_compile_definitions(can_benchmarks PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
