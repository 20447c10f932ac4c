if(NOT TARGET scv_faults)
  return()
endif()
scv_add_gtest(test_faults
  SOURCES test_fault_spec.cpp test_fault_schedule.cpp test_sensor_faults.cpp test_comm_faults.cpp
          test_actuator_plant_process.cpp test_detectors.cpp test_ledger.cpp test_fault_cli.cpp
          test_docs.cpp test_detector_config.cpp
  LIBS scv_faults)
# The scvbench subcommands' exit codes and messages (cli is configured after this directory, so
# the target is referred to by generator expression only).
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME faults_cli_inject_unknown_kind
           COMMAND $<TARGET_FILE:scvbench> inject sensor.bogus --target z)
  set_tests_properties(faults_cli_inject_unknown_kind PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "unknown fault kind 'sensor.bogus'; valid kinds: sensor.bias, .*compute.mpc_delay")
  add_test(NAME faults_cli_inject_bad_exit_code
           COMMAND sh -c "$<TARGET_FILE:scvbench> inject stuck --target rudder; test $? -eq 2")
  set_tests_properties(faults_cli_inject_bad_exit_code PROPERTIES LABELS unit)
  add_test(NAME faults_cli_inject_valid_not_reachable
           COMMAND sh -c "$<TARGET_FILE:scvbench> inject bias --target z --for 2 offset=0.2 2>&1; test $? -eq 1")
  set_tests_properties(faults_cli_inject_valid_not_reachable PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "valid fault sensor.bias on z .*for 2 s \\(offset=0.2\\), but the bench is not reachable")
  add_test(NAME faults_cli_clear_not_reachable
           COMMAND sh -c "$<TARGET_FILE:scvbench> clear f1 2>&1; test $? -eq 1")
  set_tests_properties(faults_cli_clear_not_reachable PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "cannot clear fault f1: the bench is not reachable")
endif()
# The faults wired into an in-process closed loop (needs the HIL and model libraries).
if(TARGET scv_hil)
  scv_add_gtest(test_faults_loop SOURCES test_faults_loop.cpp LIBS scv_faults scv_hil LABELS integration)
endif()
# The mpc's one-step prediction for its residual monitor (scv/faults/one_step_prediction.hpp)
# against the nonlinear plant, and the fault-free residual envelope.
if(TARGET scv_hil)
  scv_add_gtest(test_residual_prediction SOURCES test_residual_prediction.cpp LIBS scv_faults scv_hil)
endif()
if(TARGET scv_hil)
  scv_add_gtest(test_residual_isolation SOURCES test_residual_isolation.cpp LIBS scv_faults scv_hil)
endif()
