# Host unit tests of scv_can (no CAN in the host kernel: the link runs on a fake socket here) and the
# qemu harness that runs the guest tests on vcan in a real Linux kernel.
scv_add_gtest(can_unit_tests
  SOURCES test_dbc.cpp test_codec.cpp test_protocol.cpp test_candump_log.cpp test_replay.cpp
          test_gateway_link.cpp test_servo_model.cpp test_e2e.cpp
  LIBS scv_can LABELS unit can)  # as the can_cli_* tests: `ctest -L can` runs every CAN test
target_include_directories(can_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(guest)

# Per-frame costs of the library (not a test): build/bin/can_benchmarks, figures in docs/performance.md.
add_executable(can_benchmarks bench_can.cpp)
target_include_directories(can_benchmarks PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(can_benchmarks PRIVATE scv_can benchmark::benchmark)
target_compile_definitions(can_benchmarks PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

# The CAN subcommands of scvbench on the host (no bus needed): output and exit codes.
if("cli" IN_LIST SCV_COMPONENTS)
  add_test(NAME can_cli_encode_fin_command
    COMMAND scvbench can encode FIN_CMD FinDeflectionCmd=0.1 CavitatorDeflectionCmd=-0.032 --counter 3)
  set_tests_properties(can_cli_encode_fin_command PROPERTIES LABELS "unit;can"
    PASS_REGULAR_EXPRESSION "^110#E803C0FE0000030C\n$")
  add_test(NAME can_cli_decode_flags_crc
    COMMAND scvbench can decode ${CMAKE_CURRENT_SOURCE_DIR}/data/sample.log)
  set_tests_properties(can_cli_decode_flags_crc PROPERTIES LABELS "unit;can"
    PASS_REGULAR_EXPRESSION "110#E803C0FE0000030C FIN_CMD FinDeflectionCmd=0.1 CavitatorDeflectionCmd=-0.032 CmdSaturated=0 AliveCounter=3 Crc8=12 e2e=ok crc=ok\n.*110#E803C0FE00000380 FIN_CMD .* e2e=crc crc=BAD\n.*123#11 unknown")
  # Every line form canplayer reads: FD frames decode like classic ones, error frames print their
  # class and state, DROPCOUNT lines are summed.
  add_test(NAME can_cli_decode_canplayer_forms
    COMMAND sh -c "$0 can decode $1 2>&1; echo rc=$?" $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_SOURCE_DIR}/data/canplayer_forms.log)
  set_tests_properties(can_cli_decode_canplayer_forms PROPERTIES LABELS "unit;can"
    PASS_REGULAR_EXPRESSION "110##1E803C0FE0000030C FIN_CMD FinDeflectionCmd=0.1 CavitatorDeflectionCmd=-0.032 CmdSaturated=0 AliveCounter=3 Crc8=12 e2e=ok crc=ok\n.*20000044#0010000000000000 error-frame class=controller,bus-off state=bus-off\n.*123#1122334455667788_C unknown\n.*123#R8_F unknown\n.*1ABCDE01##3000102030405060708090A0B unknown\n6 frames, 0 malformed or with a CRC error, 1 error frames, 3 frames dropped by the receiver \\(1 DROPCOUNT lines\\)\nrc=0")
  # The end-to-end verdict of every frame before crc=ok|BAD (kept last on the line for scripts): ok,
  # or the first failing frame check (dlc, crc, reserved, range); one frame of each, none for a
  # foreign id. The flags_crc and canplayer_forms tests above check that "crc=ok" still ends the line.
  add_test(NAME can_cli_decode_e2e_verdict
    COMMAND sh -c "$0 can decode $1 2>&1; echo rc=$?" $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_SOURCE_DIR}/data/e2e_verdicts.log)
  set_tests_properties(can_cli_decode_e2e_verdict PROPERTIES LABELS "unit;can"
    PASS_REGULAR_EXPRESSION "110#E803C0FE0000030C FIN_CMD [^\n]* e2e=ok crc=ok\n[^\n]*210#F40100000000011D ACT_FB FinPositionMeas=0.05 [^\n]* e2e=ok crc=ok\n[^\n]*710#0102000000000031 GW_HEARTBEAT GatewayState=1 [^\n]* e2e=ok crc=ok\n[^\n]*210#F40100000000011E ACT_FB [^\n]* e2e=crc crc=BAD\n[^\n]*210#F4010000000011D0 ACT_FB [^\n]* e2e=reserved crc=ok\n[^\n]*210#FF7F0000000005B3 ACT_FB FinPositionMeas=[^ ]* [^\n]* e2e=range crc=ok\n[^\n]*210#F40100000000054B ACT_FB [^\n]* e2e=crc crc=BAD\n[^\n]*210#F401 ACT_FB malformed\\(dlc 2, expected 8\\) e2e=dlc\n[^\n]*123#11 unknown\n9 frames, 3 malformed or with a CRC error, 5 failing an end-to-end frame check \\(e2e != ok\\)\nrc=0")
  # A bad line among them: exit 2 naming file and line.
  add_test(NAME can_cli_decode_bad_line
    COMMAND sh -c "cp $1 $2 && printf '(1.000000) vcan0 110##1E8033\\n' >> $2 && $0 can decode $2 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_SOURCE_DIR}/data/canplayer_forms.log ${CMAKE_CURRENT_BINARY_DIR}/bad_forms.log)
  set_tests_properties(can_cli_decode_bad_line PROPERTIES LABELS "unit;can"
    PASS_REGULAR_EXPRESSION "bad_forms.log:9: frame data 'E8033' has an odd number of hex digits.*rc=2")
  # Bad input exits 2, naming the problem (PASS_REGULAR_EXPRESSION ignores the exit code: printed).
  add_test(NAME can_cli_replay_bad_input
    COMMAND sh -c "$0 replay ${CMAKE_CURRENT_SOURCE_DIR}/data/sample.log --speed 0 --iface vcan0; test $? -eq 2" $<TARGET_FILE:scvbench>)
  add_test(NAME can_cli_replay_malformed_log
    COMMAND sh -c "printf '(1.000000) vcan0 110#0\\n' > $1 && $0 replay $1 --iface vcan0 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/malformed.log)
  set_tests_properties(can_cli_replay_bad_input can_cli_replay_malformed_log PROPERTIES LABELS "unit;can")
  set_tests_properties(can_cli_replay_malformed_log PROPERTIES
    PASS_REGULAR_EXPRESSION "malformed.log:1: frame data '0' has an odd number of hex digits.*rc=2")
  # Numbers out of range are bad input naming the field (and file and line), not a bare "stoi".
  add_test(NAME can_cli_replay_timestamp_out_of_range
    COMMAND sh -c "printf '(100000000000000000000.000000) vcan0 110#00\\n' > $1 && $0 replay $1 --iface vcan0 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/huge_time.log)
  set_tests_properties(can_cli_replay_timestamp_out_of_range PROPERTIES
    PASS_REGULAR_EXPRESSION "huge_time.log:1: timestamp '100000000000000000000.000000' out of range.*rc=2")
  add_test(NAME can_cli_decode_dbc_length_out_of_range
    COMMAND sh -c "printf 'BO_ 16 A: 8 N\\n SG_ S : 0|99999999999@1+ (1,0) [0|1] \"\" N\\n' > $1 && $0 can decode /dev/null --dbc $1 2>&1; echo rc=$?"
            $<TARGET_FILE:scvbench> ${CMAKE_CURRENT_BINARY_DIR}/huge_length.dbc)
  set_tests_properties(can_cli_decode_dbc_length_out_of_range PROPERTIES
    PASS_REGULAR_EXPRESSION "huge_length.dbc:2: signal S: length 99999999999 not in 1..64.*rc=2")
  add_test(NAME can_cli_encode_counter_out_of_range
    COMMAND sh -c "$0 can encode FIN_CMD FinDeflectionCmd=0.1 --counter 99999999999 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>)
  set_tests_properties(can_cli_encode_counter_out_of_range PROPERTIES
    PASS_REGULAR_EXPRESSION "--counter '99999999999' must be an integer >= 0.*rc=2")
  add_test(NAME can_cli_encode_nan
    COMMAND sh -c "$0 can encode FIN_CMD FinDeflectionCmd=nan 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>)
  set_tests_properties(can_cli_encode_nan PROPERTIES
    PASS_REGULAR_EXPRESSION "encode: 'nan' is not a finite number.*rc=2")
  # --map takes canplayer's order OUT=LOGGED: the reversed one (sample.log is logged on vcan0) is bad
  # input naming the fix, before any interface is opened; --ids with 4 digits is neither 11- nor 29-bit.
  add_test(NAME can_cli_replay_reversed_map
    COMMAND sh -c "$0 replay $1 --iface vcan9 --map vcan0=vcan1 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>
            ${CMAKE_CURRENT_SOURCE_DIR}/data/sample.log)
  set_tests_properties(can_cli_replay_reversed_map PROPERTIES PASS_REGULAR_EXPRESSION
    "--map vcan0=vcan1: .*sample.log has no frame logged on vcan1 \\(logged: vcan0\\); --map takes canplayer's order OUT=LOGGED; did you mean --map vcan1=vcan0\\?.*rc=2")
  add_test(NAME can_cli_replay_ids_ambiguous
    COMMAND sh -c "$0 replay $1 --iface vcan0 --ids 0110 2>&1; echo rc=$?" $<TARGET_FILE:scvbench>
            ${CMAKE_CURRENT_SOURCE_DIR}/data/sample.log)
  set_tests_properties(can_cli_replay_ids_ambiguous PROPERTIES PASS_REGULAR_EXPRESSION
    "--ids: '0110': write an 11-bit id with up to 3 hex digits \\(110\\) and a 29-bit one with 8.*rc=2")
  set_tests_properties(can_cli_replay_reversed_map can_cli_replay_ids_ambiguous PROPERTIES LABELS "unit;can")
  set_tests_properties(can_cli_replay_timestamp_out_of_range can_cli_decode_dbc_length_out_of_range
    can_cli_encode_counter_out_of_range can_cli_encode_nan PROPERTIES LABELS "unit;can")
endif()
