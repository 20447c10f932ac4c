scv_add_gtest(hil_unit_tests
  SOURCES reference_test.cpp sensor_emulator_test.cpp actuator_model_test.cpp metrics_test.cpp scenario_test.cpp
  LIBS scv_hil)
# Closed loop with the nonlinear plant (a few seconds of simulated time in total).
scv_add_gtest(hil_loop_tests SOURCES inprocess_loop_test.cpp closed_loop_run_test.cpp LIBS scv_hil)
scv_add_gtest(scv_report_tests SOURCES report_test.cpp LIBS scv_hil)

# scvbench summary on a closed-loop run directory, and its bad-input contract.
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME hil_cli_summary_of_a_run
    COMMAND sh -c "$0 closed-loop ${SCV_CONFIG_DIR}/scenarios/step.yaml --out $1 >/dev/null && $0 summary $1"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/summary-run)
  set_tests_properties(hil_cli_summary_of_a_run PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION
    "summary-run: step, baseline, inprocess, 125 of 125 ticks, completed\n  settling time +[0-9.]+ s\n  overshoot +[0-9.]+ %\n  peak planing force +[0-9.]+ N \\([0-9]+ wall contacts\\)\n  RMS depth error +[0-9.]+ m\n  solve time +p50 [0-9.]+ ms, p99 [0-9.]+ ms, max [0-9.]+ ms\n  deadline misses +0\n")
  add_test(NAME hil_cli_summary_bad_input
    COMMAND sh -c "mkdir -p $1 && printf '{\\n  \"a\": [1,\\n' > $1/summary.json && $0 summary $1 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/summary-bad)
  set_tests_properties(hil_cli_summary_bad_input PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "summary-bad/summary.json:[0-9]+: not JSON: .*rc=2")
endif()
