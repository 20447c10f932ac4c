# Tests of the SDP layer (scv_sdp), the CSDP agreement tests and the LMI controllers' tests
# (which live here so that their CMakeLists belongs to the sdp engineer).
scv_add_gtest(sdp_tests
  SOURCES sdpa_io_test.cpp lmi_problem_test.cpp ipm_solver_test.cpp
  LIBS scv_sdp)
target_include_directories(sdp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(TARGET scv_sdp_csdp)
  scv_add_gtest(sdp_csdp_tests SOURCES csdp_agreement_test.cpp LIBS scv_sdp_csdp)
  target_include_directories(sdp_csdp_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()

# The controllers' tests need scv_model and scv_control (configured after this directory: targets
# are resolved by name at generate time) and, for the closed loop, scv_hil.
if(TARGET scv_sdp_csdp AND "model" IN_LIST SCV_COMPONENTS AND "control" IN_LIST SCV_COMPONENTS)
  set(lmi_sources lmi_controller_test.cpp)
  set(lmi_libs scv_control scv_model scv_common scv_sdp_csdp)
  if("hil" IN_LIST SCV_COMPONENTS)
    list(APPEND lmi_sources lmi_closed_loop_test.cpp)
    list(APPEND lmi_libs scv_hil)
  endif()
  scv_add_gtest(sdp_lmi_controller_tests SOURCES ${lmi_sources} LIBS ${lmi_libs})
  target_include_directories(sdp_lmi_controller_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endif()
