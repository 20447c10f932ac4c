scv_add_gtest(hil_unit_tests
  SOURCES reference_test.cpp sensor_emulator_test.cpp actuator_model_test.cpp metrics_test.cpp scenario_test.cpp
  LIBS scv_hil)
# Closed loop with the nonlinear plant (a few seconds of simulated time in total).
scv_add_gtest(hil_loop_tests SOURCES inprocess_loop_test.cpp closed_loop_run_test.cpp roa_test.cpp LIBS scv_hil)
scv_add_gtest(scv_report_tests SOURCES report_test.cpp LIBS scv_hil)

# scvbench summary on a closed-loop run directory, and its bad-input contract.
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME hil_cli_summary_of_a_run
    COMMAND sh -c "$0 closed-loop ${SCV_CONFIG_DIR}/scenarios/step.yaml --out $1 >/dev/null && $0 summary $1"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/summary-run)
  set_tests_properties(hil_cli_summary_of_a_run PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION
    "summary-run: step, baseline, inprocess, 125 of 125 ticks, completed\n  settling time +[0-9.]+ s\n  overshoot +[0-9.]+ %\n  peak planing force +[0-9.]+ N \\([0-9]+ wall contacts\\)\n  RMS depth error +[0-9.]+ m\n  solve time +p50 [0-9.]+ ms, p99 [0-9.]+ ms, max [0-9.]+ ms\n  deadline misses +0\n  max \\|delta\\| f / c +[0-9.]+ / [0-9.]+ rad, rate [0-9.]+ / [0-9.]+ rad/s, 0 clipped steps\n  statuses \\(not ok\\) +not_ready 3\n")
  add_test(NAME hil_cli_summary_bad_input
    COMMAND sh -c "mkdir -p $1 && printf '{\\n  \"a\": [1,\\n' > $1/summary.json && $0 summary $1 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/summary-bad)
  set_tests_properties(hil_cli_summary_bad_input PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "summary-bad/summary.json:[0-9]+: not JSON: .*rc=2")
  # The residual predicts with the deflection the scenario's servo reaches, not the command: the
  # constrained lmi-fcv's moves on the rate bound (hil-step: 8 ms lag) raise no detection, so the
  # 1 m step ends "ok" with none unattributed (with the command it was a 1.8x "sensor step" on w).
  add_test(NAME hil_cli_lagging_servo_raises_no_residual_alarm
    COMMAND sh -c "$0 closed-loop ${SCV_CONFIG_DIR}/scenarios/hil-step.yaml --set mpc.controller=lmi-fcv --out $1 >/dev/null && tr -d '\\n ' < $1/summary.json"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/lagging-servo)
  set_tests_properties(hil_cli_lagging_servo_raises_no_residual_alarm PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "\"verdict\":\"ok\".*\"unattributed_detections\":\\[\\]")
  # scvbench roa: a coarse real search writes roa.json and roa.md and prints the table; bad flags
  # exit 2 naming the flag.
  add_test(NAME hil_cli_roa_baseline_coarse
    COMMAND sh -c "rm -rf $1 && $0 roa ${SCV_CONFIG_DIR}/scenarios/hil-step.yaml --controllers baseline --resolution 0.5 --quiet --out $1 && test -s $1/roa.json && test -s $1/roa.md && echo files-ok"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/roa-run)
  set_tests_properties(hil_cli_roa_baseline_coarse PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "\\| baseline \\| [1-4]\\.[0-9]+ \\| [1-4]\\.[0-9]+ \\|.*files-ok")
  add_test(NAME hil_cli_roa_bad_flags
    COMMAND sh -c "$0 roa ${SCV_CONFIG_DIR}/scenarios/hil-step.yaml --resolution x 2>&1; echo rc=$?; $0 roa ${SCV_CONFIG_DIR}/scenarios/hil-step.yaml --controllers pid --out $1 2>&1; echo rc=$?; $0 roa ${SCV_CONFIG_DIR}/scenarios/hil-sine-2pi.yaml --out $1 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/roa-bad)
  set_tests_properties(hil_cli_roa_bad_flags PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION
    "--resolution: expected a number > 0, got 'x'
rc=2
.*--controllers: unknown controller 'pid'.*
rc=2
.*hil-sine-2pi.yaml:[0-9]+: key 'reference.type': .*
rc=2
$")
  # deploy/constrained-table.sh: one controller over hil-step's three variants gives a row each,
  # with every column filled (python3 reads summary.json); an unknown flag is bad usage.
  add_test(NAME hil_constrained_table_script
    COMMAND sh -c "$0/deploy/constrained-table.sh --build $1/.. --controllers baseline --scenarios hil-step --out $2 2>/dev/null; echo rc=$?; $0/deploy/constrained-table.sh --bogus 2>&1; echo rc=$?"
            ${SCV_SOURCE_DIR} $<TARGET_FILE_DIR:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/constrained-table)
  set_tests_properties(hil_constrained_table_script PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION
    "\\| hil-step \\| nominal \\| baseline \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ \\| [0-9.]+ / [0-9.]+ \\| [0-9.]+ / [0-9.]+ \\| [0-9]+ \\| [0-9.]+ / [0-9.]+ \\| [^|]+ \\| 0 \\|
\\| hil-step \\| cavity-0.8 \\| baseline .*
\\| hil-step \\| cavity-1.2 \\| baseline .*
rc=0
constrained-table.sh: unknown argument '--bogus'
rc=2")
  # Bad input exits 2 naming file, key and line, before anything is written.
  add_test(NAME hil_cli_closed_loop_directory_as_scenario
    COMMAND sh -c "$0 closed-loop ${SCV_CONFIG_DIR}/scenarios --out $1 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/cl-dir-scenario)
  set_tests_properties(hil_cli_closed_loop_directory_as_scenario PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "scenarios: not a regular file
rc=2")
  add_test(NAME hil_cli_closed_loop_initial_state_out_of_bounds
    COMMAND sh -c "printf 'duration_s: 0.1\\ninitial_state:\\n  z: 1e308\\n' > $1.yaml && $0 closed-loop $1.yaml --out $1 2>&1; echo rc=$?; test ! -e $1"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/cl-z)
  set_tests_properties(hil_cli_closed_loop_initial_state_out_of_bounds PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "cl-z.yaml:3: key 'initial_state.z': must be within the sample validator's bounds \\[-100, 100\\].*rc=2")
  add_test(NAME hil_cli_closed_loop_empty_out
    COMMAND sh -c "$0 closed-loop ${SCV_CONFIG_DIR}/scenarios/step.yaml --out '' 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>)
  set_tests_properties(hil_cli_closed_loop_empty_out PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "--out needs a directory, got ''
rc=2")
  # --out: an earlier run's directory is reused without its stale files, a foreign one refused.
  add_test(NAME hil_cli_closed_loop_out_reuse
    COMMAND sh -c "rm -rf $1 && mkdir -p $1 && touch $1/mine.txt && $0 closed-loop ${SCV_CONFIG_DIR}/scenarios/step.yaml --out $1 2>&1; echo rc=$?; rm $1/mine.txt; $0 closed-loop ${SCV_CONFIG_DIR}/scenarios/step.yaml --out $1 >/dev/null 2>&1; touch $1/rt_plant.csv $1/keep.txt && $0 closed-loop ${SCV_CONFIG_DIR}/scenarios/step.yaml --out $1 >/dev/null 2>&1; echo rc=$?; ls $1"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/cl-reuse)
  set_tests_properties(hil_cli_closed_loop_out_reuse PROPERTIES LABELS unit
    PASS_REGULAR_EXPRESSION "not a run directory of the bench.*
rc=2
rc=0
actuator_state.csv
control_command.csv
keep.txt
plant_truth.csv
scenario.resolved.yaml
sensor_sample.csv
summary.json
timing.csv
$")
endif()

# scvbench campaign: run list, local executor (determinism across --jobs, --limit, resume), strict
# campaign files, Wilson interval. Runs scvbench, so it is built first.
if("cli" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(hil_campaign_tests SOURCES campaign_test.cpp LIBS scv_hil LABELS integration)
  add_dependencies(hil_campaign_tests scvbench)
endif()

# scvbench campaign --executor slurm against a real single-node Slurm started on this machine by
# deploy/slurm-single-node.sh (fixture slurm_up / slurm_down; needs root, slurm-wlm and munge: a
# missing one fails, never skips). Label slurm, serial (one cluster, fixed ports).
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME slurm_up COMMAND ${SCV_SOURCE_DIR}/deploy/slurm-single-node.sh up)
  add_test(NAME slurm_down COMMAND ${SCV_SOURCE_DIR}/deploy/slurm-single-node.sh down)
  add_test(NAME hil_campaign_slurm
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/campaign_slurm_test.sh ${CMAKE_RUNTIME_OUTPUT_DIRECTORY} ${SCV_CONFIG_DIR})
  set_tests_properties(slurm_up PROPERTIES FIXTURES_SETUP slurm LABELS slurm RUN_SERIAL TRUE)
  set_tests_properties(slurm_down PROPERTIES FIXTURES_CLEANUP slurm LABELS slurm RUN_SERIAL TRUE)
  set_tests_properties(hil_campaign_slurm PROPERTIES FIXTURES_REQUIRED slurm LABELS slurm RUN_SERIAL TRUE TIMEOUT 300)
endif()
