# Tests of the SDP layer (scv_sdp), the CSDP agreement tests and the LMI controllers' tests
# (which live here so that their CMakeLists belongs to the sdp engineer).
scv_add_gtest(sdp_tests
  SOURCES sdpa_io_test.cpp lmi_problem_test.cpp ipm_solver_test.cpp small_dense_test.cpp
  LIBS scv_sdp)
target_include_directories(sdp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(TARGET scv_sdp_csdp)
  scv_add_gtest(sdp_csdp_tests SOURCES csdp_agreement_test.cpp LIBS scv_sdp_csdp)
  target_include_directories(sdp_csdp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# The controllers' tests need scv_model and scv_control (configured after this directory: targets
# are resolved by name at generate time). The closed loop uses scv_model's plant directly.
if(TARGET scv_sdp_csdp AND "model" IN_LIST SCV_COMPONENTS AND "control" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(sdp_arrow_tests SOURCES arrow_compression_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_arrow_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(sdp_arrow_tests PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
  scv_add_gtest(sdp_lmi_controller_tests
    SOURCES lmi_controller_test.cpp lmi_closed_loop_test.cpp lmi_speedup_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_lmi_controller_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # lmi-ordinary's / sfc's tie-break (docs/controller.md, choice 16)
  scv_add_gtest(sdp_lmi_tiebreak_tests SOURCES lmi_tiebreak_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_lmi_tiebreak_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  # lmi-fcv's exact eq. 30 split (docs/controller.md, choice 18)
  scv_add_gtest(sdp_lmi_eq30_split_tests SOURCES lmi_eq30_split_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_lmi_eq30_split_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# scvbench sdp solve/export end to end (the binary is built by bench/cli, configured last).
if("cli" IN_LIST SCV_COMPONENTS AND "hil" IN_LIST SCV_COMPONENTS AND "control" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(sdp_cli_tests SOURCES sdp_cli_test.cpp LIBS scv_sdp)
  target_include_directories(sdp_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_dependencies(sdp_cli_tests scvbench)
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
