# The baseline's design and laws; with scv_hil also its closed loop with the actuator limits.
if(TARGET scv_hil)
  scv_add_gtest(control_baseline_tests
    SOURCES riccati_test.cpp baseline_test.cpp factory_test.cpp baseline_saturation_test.cpp
            baseline_closed_loop_test.cpp
    LIBS scv_control scv_common scv_hil)
else()
  scv_add_gtest(control_baseline_tests
    SOURCES riccati_test.cpp baseline_test.cpp factory_test.cpp baseline_saturation_test.cpp
    LIBS scv_control scv_common)
endif()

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

# lmpc: its QP solver against Ipopt, its configuration and reactions, and the closed loop with the
# scenario's actuator limits (the in-process loop of scv_hil).
scv_add_gtest(control_lmpc_qp_tests SOURCES dense_qp_test.cpp LIBS scv_qp_ipopt scv_control scv_model scv_common)
if(TARGET scv_hil)
  scv_add_gtest(control_lmpc_tests SOURCES lmpc_test.cpp lmpc_closed_loop_test.cpp LIBS scv_control scv_hil)
endif()

# A mistyped mpc.lmpc key stops scvbench with exit 2, naming the file, the key and the line.
if("cli" IN_LIST SCV_COMPONENTS AND TARGET scv_hil)
  add_test(NAME control_cli_lmpc_unknown_key
    COMMAND sh -c "mkdir -p $1 && printf 'duration_s: 0.1\\nmpc:\\n  controller: lmpc\\n  lmpc:\\n    horizn: 20\\n' > $1/bad.yaml && $0 closed-loop $1/bad.yaml --out $1/run 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/lmpc-bad)
  set_tests_properties(control_cli_lmpc_unknown_key PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "lmpc-bad/bad.yaml:5: key 'mpc.lmpc.horizn': unknown key\nrc=2")
endif()

# The constrained LMI problems (docs/constrained.md): certificates, CSDP, the closed loop.
if(TARGET scv_sdp_csdp AND TARGET scv_hil)
  scv_add_gtest(control_lmi_constrained_tests SOURCES lmi_constrained_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp scv_hil)
  target_include_directories(control_lmi_constrained_tests PRIVATE ${SCV_SOURCE_DIR}/tests/sdp)
  # mpc.lmi.terminal: scaled (the rate form's scaled terminal set)
  scv_add_gtest(control_lmi_scaled_terminal_tests SOURCES lmi_scaled_terminal_test.cpp
    LIBS scv_control scv_model scv_common scv_sdp_csdp scv_hil)
  target_include_directories(control_lmi_scaled_terminal_tests PRIVATE ${SCV_SOURCE_DIR}/tests/sdp)
endif()

# nmpc: its model and derivatives, the NLP's optimality, the linear case, configuration, reactions,
# and the closed loop with the scenario's actuator limits (the in-process loop of scv_hil).
if(TARGET scv_hil)
  scv_add_gtest(control_nmpc_tests SOURCES nmpc_test.cpp LIBS scv_control scv_hil scv_model)
endif()

# A mistyped mpc.nmpc key stops scvbench with exit 2, naming the file, the key and the line.
if("cli" IN_LIST SCV_COMPONENTS AND TARGET scv_hil)
  add_test(NAME control_cli_nmpc_unknown_key
    COMMAND sh -c "mkdir -p $1 && printf 'duration_s: 0.1\\nmpc:\\n  controller: nmpc\\n  nmpc:\\n    horizn: 20\\n' > $1/bad.yaml && $0 closed-loop $1/bad.yaml --out $1/run 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/nmpc-bad)
  set_tests_properties(control_cli_nmpc_unknown_key PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "nmpc-bad/bad.yaml:5: key 'mpc.nmpc.horizn': unknown key\nrc=2")
endif()
