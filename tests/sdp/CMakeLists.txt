# Tests of the SDP layer (scv_sdp) and the CSDP agreement tests. The LMI controllers' tests are in
# tests/control (they share lmi_test_model.hpp, kept here for the IPM tests on the online problem).
scv_add_gtest(sdp_tests
  SOURCES sdpa_io_test.cpp lmi_problem_test.cpp ipm_solver_test.cpp small_dense_test.cpp
  LIBS scv_sdp)
target_include_directories(sdp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(TARGET scv_sdp_csdp)
  scv_add_gtest(sdp_csdp_tests SOURCES csdp_agreement_test.cpp LIBS scv_sdp_csdp)
  target_include_directories(sdp_csdp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# The arrow presolve on the online problem needs scv_model and scv_control (configured after this
# directory: targets are resolved by name at generate time).
if(TARGET scv_sdp_csdp AND "model" IN_LIST SCV_COMPONENTS AND "control" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(sdp_arrow_tests SOURCES arrow_compression_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_arrow_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(sdp_arrow_tests PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
endif()

# scvbench sdp solve/export end to end (the binary is built by bench/cli, configured last).
if("cli" IN_LIST SCV_COMPONENTS AND "hil" IN_LIST SCV_COMPONENTS AND "control" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(sdp_cli_tests SOURCES sdp_cli_test.cpp LIBS scv_sdp)
  target_include_directories(sdp_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(sdp_cli_tests scvbench)
  # Bounded input: a stream without newlines, a 26-byte file declaring a 20000 block (~90 GiB to
  # solve) and a small problem under a smaller --max-memory-mb are refused with exit 2, naming the line.
  add_test(NAME sdp_cli_solve_dev_zero
    COMMAND sh -c "timeout 20 $0 sdp solve /dev/zero 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>)
  set_tests_properties(sdp_cli_solve_dev_zero PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "/dev/zero:1: line is longer than 1048576 bytes.*rc=2")
  add_test(NAME sdp_cli_solve_oversized_block
    COMMAND sh -c "printf '1\\n1\\n20000\\n1.0\\n' > $1 && timeout 20 $0 sdp solve $1 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/oversized.dat-s)
  set_tests_properties(sdp_cli_solve_oversized_block PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "oversized.dat-s:3: solving this problem needs about [0-9]+ MiB.*limit of 4096 MiB \\(--max-memory-mb raises it\\).*rc=2")
  add_test(NAME sdp_cli_solve_max_memory_mb
    COMMAND sh -c "printf '1\\n1\\n500\\n1.0\\n' > $1 && $0 sdp solve $1 --max-memory-mb 10 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/mid.dat-s)
  set_tests_properties(sdp_cli_solve_max_memory_mb PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "mid.dat-s:3: solving this problem needs about 57 MiB.*limit of 10 MiB.*rc=2")
endif()

# IpmSolver's prepared-structure cache: bitwise the fresh solve (random SDPs, the online problem).
if("model" IN_LIST SCV_COMPONENTS AND "control" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(sdp_ipm_cache_tests SOURCES ipm_cache_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp)
  target_include_directories(sdp_ipm_cache_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(sdp_ipm_cache_tests PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
  # The IPM's vertex lanes: bitwise the one-block path (online problems, the controller loop, random copies).
  scv_add_gtest(sdp_ipm_lanes_tests SOURCES ipm_lanes_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp)
  target_include_directories(sdp_ipm_lanes_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(sdp_ipm_lanes_tests PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
endif()
