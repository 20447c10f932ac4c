# Unit tests of the supervisor's parts that need no running bench: the bench map, the fault
# command on the wire, the summary's metrics of a recording.
scv_add_gtest(supervisor_unit_tests SOURCES test_supervisor.cpp LIBS scv_supervisor)

# scvbench run's --out: '' and a directory that is not a run's are bad input, refused before any
# service starts (cli is configured after this directory: the target by generator expression).
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME supervisor_cli_run_empty_out
    COMMAND sh -c "$0 run ${SCV_CONFIG_DIR}/scenarios/step.yaml --out '' 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>)
  set_tests_properties(supervisor_cli_run_empty_out PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "--out needs a directory, got ''\nrc=2")
  add_test(NAME supervisor_cli_run_foreign_out
    COMMAND sh -c "rm -rf $1 && mkdir -p $1 && touch $1/mine.txt && $0 run ${SCV_CONFIG_DIR}/scenarios/step.yaml --out $1 2>&1; echo rc=$?; ls $1"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/run-foreign-out)
  set_tests_properties(supervisor_cli_run_foreign_out PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "run-foreign-out: --out is a non-empty directory that is not a run directory of the bench.*\nrc=2\nmine.txt\n$")
endif()
