# Unit tests of the supervisor's parts that need no running bench: the bench map, the fault
# command on the wire, the summary's metrics of a recording.
scv_add_gtest(supervisor_unit_tests SOURCES test_supervisor.cpp test_live_state.cpp test_placement.cpp LIBS scv_supervisor)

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

# scvbench down with a forged state file naming a live process that is not a supervisor: refused
# (exit 1) and the process not signalled.
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME supervisor_cli_down_forged_state
    COMMAND sh -c "sleep 30 & p=$!; mkdir -p $1; printf '{\"pid\": %d, \"domain\": 5, \"run_dir\": \"x\", \"scenario\": \"s\", \"qos\": \"\", \"exe\": \"%s\", \"start_time\": 0}' $p $0 > $1/current.json; SCVBENCH_UP_STATE=$1/current.json $0 down 2>&1; echo rc=$?; sleep 0.2; kill -0 $p && echo alive; kill $p"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/down-forged)
  set_tests_properties(supervisor_cli_down_forged_state PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "scvbench down: no bench is up \\(refusing .*current.json: process [0-9]+ is not the bench's supervisor.*\nrc=1\nalive\n")
endif()

# --placement: a bad placement file, and a real-time restart of a service placed on another host,
# are bad input (exit 2) naming file, key and line, refused before anything starts (no ssh is tried).
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME supervisor_cli_run_bad_placement
    COMMAND sh -c "mkdir -p $1 && printf 'supervisor: ctl\\nhosts:\\n  ctl: {address: 10.0.0.4}\\nservices: {mcp: ctl}\\n' > $1/p.yaml && $0 run ${SCV_CONFIG_DIR}/scenarios/step.yaml --placement $1/p.yaml --out $1/run 2>&1; echo rc=$?; ls $1"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/bad-placement)
  set_tests_properties(supervisor_cli_run_bad_placement PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "p.yaml:4: key 'services.mcp': unknown service \\(this run starts: plant, sensor-emulator, mpc, actuator-gateway\\)\nrc=2\np.yaml\n$")
  add_test(NAME supervisor_cli_run_placed_realtime_restart
    COMMAND sh -c "mkdir -p $1 && printf 'supervisor: ctl\\nhosts:\\n  ctl: {address: 10.0.0.4}\\n  t: {address: 10.0.0.2, ssh: root@10.0.0.2}\\nservices: {mpc: t}\\n' > $1/p.yaml && $0 run ${SCV_CONFIG_DIR}/scenarios/step.yaml --mode realtime --placement $1/p.yaml --out $1/run --set 'faults=[{id: k, kind: process.kill, target: mpc, start_s: 0.5, duration_s: 0.2}]' 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/placed-restart)
  set_tests_properties(supervisor_cli_run_placed_realtime_restart PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "key 'faults\\[0\\].duration_s': process.kill of mpc with a restart \\(duration_s\\) in real time: mpc is placed on host t.*\nrc=2\n$")
  # remote-exec's --realtime-priority: a SCHED_FIFO priority 1..98 or 0 (off); anything else is exit 2
  # before the program starts (it would have printed 'started')
  add_test(NAME supervisor_cli_remote_exec_bad_priority
    COMMAND sh -c "$0 remote-exec --realtime-priority 99 -- /bin/echo started 2>&1; echo rc=$?; $0 remote-exec --realtime-priority x -- /bin/echo started 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench>)
  set_tests_properties(supervisor_cli_remote_exec_bad_priority PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "^scvbench remote-exec: --realtime-priority needs an integer in 0..98, got '99'\nrc=2\nscvbench remote-exec: --realtime-priority needs an integer in 0..98, got 'x'\nrc=2\n$")
endif()
