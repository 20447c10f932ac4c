# Tests that need SocketCAN: built here, run only inside the qemu guest by the harness (the host
# kernel has no CAN). One ctest entry boots the guest once and runs every group of vcan.list.
add_executable(can_guest_tests guest_tests.cpp)
target_link_libraries(can_guest_tests PRIVATE scv_can GTest::gtest GTest::gtest_main)
target_compile_definitions(can_guest_tests PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

# The servo emulator is built with the services (services/CMakeLists.txt wires CAN into the bench).
if(NOT TARGET scv-fin-servo)
  message(WARNING "tests/can: the guest tests need scv-fin-servo: add the services component (SCV_COMPONENTS)")
  return()
endif()
if(TARGET scvbench OR "cli" IN_LIST SCV_COMPONENTS)
  set(_guest_bins --bin $<TARGET_FILE:can_guest_tests> --bin ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/scvbench
                  --bin $<TARGET_FILE:scv-fin-servo>)
else()
  set(_guest_bins --bin $<TARGET_FILE:can_guest_tests> --bin $<TARGET_FILE:scv-fin-servo>)
endif()
add_test(NAME can_guest_vcan
  COMMAND ${SCV_SOURCE_DIR}/tests/can/qemu/run-in-guest.sh
          --tests ${CMAKE_CURRENT_SOURCE_DIR}/vcan.list ${_guest_bins}
          --copy ${SCV_CONFIG_DIR}/can=${SCV_CONFIG_DIR}/can
          --timeout 400)
set_tests_properties(can_guest_vcan PROPERTIES LABELS "can" TIMEOUT 450)

# The harness's prerequisites for --can-controllers on the host (nothing boots): a missing driver
# module or qemu device is exit 2 naming it.
add_test(NAME can_guest_harness_prereqs
  COMMAND ${SCV_SOURCE_DIR}/tests/can/qemu/test-harness-prereqs.sh ${SCV_SOURCE_DIR}/tests/can/qemu/run-in-guest.sh
          ${CMAKE_CURRENT_BINARY_DIR}/harness-prereqs)
set_tests_properties(can_guest_harness_prereqs PROPERTIES LABELS "unit;can" PASS_REGULAR_EXPRESSION "harness-prereqs: PASS")

# Benchmarks through the guest kernel (run with bench.list; see docs/performance.md).
add_executable(can_guest_benchmarks guest_benchmarks.cpp)
target_link_libraries(can_guest_benchmarks PRIVATE scv_can benchmark::benchmark)
target_compile_definitions(can_guest_benchmarks PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

# The closed lockstep loop over vcan (closed_loop.sh): registered at the end of the configure step,
# once the services and scvbench targets exist (they are defined after this directory).
function(scv_can_add_closed_loop_test)
  set(guest_dir ${SCV_SOURCE_DIR}/tests/can/guest)
  if(TARGET scv-actuator-gateway AND TARGET scv-plant AND TARGET scv-sensor-emulator AND TARGET scv-mpc
     AND TARGET scvbench AND TARGET scv-fin-servo)
    file(READ ${guest_dir}/closed_loop.list _list)
    string(REPLACE "CONFIG_DIR" "${SCV_CONFIG_DIR}" _list "${_list}")
    file(WRITE ${CMAKE_BINARY_DIR}/tests/can/guest/closed_loop.list "${_list}")
    add_test(NAME can_guest_closed_loop
      COMMAND ${SCV_SOURCE_DIR}/tests/can/qemu/run-in-guest.sh
              --tests ${CMAKE_BINARY_DIR}/tests/can/guest/closed_loop.list
              --bin $<TARGET_FILE:scvbench> --bin $<TARGET_FILE:scv-fin-servo>
              --bin $<TARGET_FILE:scv-plant> --bin $<TARGET_FILE:scv-sensor-emulator>
              --bin $<TARGET_FILE:scv-mpc> --bin $<TARGET_FILE:scv-actuator-gateway>
              --copy ${SCV_CONFIG_DIR}=${SCV_CONFIG_DIR}
              --copy ${guest_dir}/closed_loop.sh=/scv/tests/closed_loop.sh
              --memory 1024 --timeout 700 --test-timeout 600)
    # Three lockstep runs of four DDS processes under TCG (model path, CAN path, CAN path with
    # actuator.can_tx_failure): 274 s measured on a host at load 3 (two runs took ~85 s idle).
    set_tests_properties(can_guest_closed_loop PROPERTIES LABELS "can" TIMEOUT 760)

    # The same loop over two real controller drivers (qemu's kvaser_pci, SJA1000, on one emulated
    # bus) and the controllers' error behaviour (hw.list, hw_closed_loop.sh).
    file(READ ${guest_dir}/hw.list _hw)
    string(REPLACE "CONFIG_DIR" "${SCV_CONFIG_DIR}" _hw "${_hw}")
    file(WRITE ${CMAKE_BINARY_DIR}/tests/can/guest/hw.list "${_hw}")
    add_test(NAME can_guest_hw
      COMMAND ${SCV_SOURCE_DIR}/tests/can/qemu/run-in-guest.sh
              --tests ${CMAKE_BINARY_DIR}/tests/can/guest/hw.list --can-controllers 2
              --bin $<TARGET_FILE:can_guest_tests>
              --bin $<TARGET_FILE:scvbench> --bin $<TARGET_FILE:scv-fin-servo>
              --bin $<TARGET_FILE:scv-plant> --bin $<TARGET_FILE:scv-sensor-emulator>
              --bin $<TARGET_FILE:scv-mpc> --bin $<TARGET_FILE:scv-actuator-gateway>
              --copy ${SCV_CONFIG_DIR}=${SCV_CONFIG_DIR}
              --copy ${guest_dir}/hw_closed_loop.sh=/scv/tests/hw_closed_loop.sh
              --memory 1024 --timeout 300 --test-timeout 240)
    set_tests_properties(can_guest_hw PROPERTIES LABELS "can" TIMEOUT 330)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL scv_can_add_closed_loop_test)
