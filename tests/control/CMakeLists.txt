scv_add_gtest(control_baseline_tests
  SOURCES riccati_test.cpp baseline_test.cpp factory_test.cpp
  LIBS scv_control scv_common)

# The LMI controllers against CSDP and in closed loop on scv_model's plant (the executables keep
# the names they had under tests/sdp). Their model and solver helper, lmi_test_model.hpp, is in
# tests/sdp, shared with the IPM tests on the online problem.
if(TARGET scv_sdp_csdp)
  scv_add_gtest(sdp_lmi_controller_tests
    SOURCES lmi_controller_test.cpp lmi_closed_loop_test.cpp lmi_speedup_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_lmi_controller_tests PRIVATE ${SCV_SOURCE_DIR}/tests/sdp)
  # lmi-ordinary's / sfc's tie-break (docs/controller.md, choice 16)
  scv_add_gtest(sdp_lmi_tiebreak_tests SOURCES lmi_tiebreak_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_lmi_tiebreak_tests PRIVATE ${SCV_SOURCE_DIR}/tests/sdp)
  # lmi-fcv's exact eq. 30 split (docs/controller.md, choice 18)
  scv_add_gtest(sdp_lmi_eq30_split_tests SOURCES lmi_eq30_split_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp)
  target_include_directories(sdp_lmi_eq30_split_tests PRIVATE ${SCV_SOURCE_DIR}/tests/sdp)
endif()
