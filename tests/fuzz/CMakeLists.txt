# libFuzzer targets, one per parser (SCV_FUZZ=ON, clang; deploy/fuzz.sh, docs/fuzzing.md). Each
# feeds its input through the entry point users hit.
#
# The parsers are compiled from their own sources here rather than linked from the component
# libraries: those hold the controllers and the SDP solver too, which take most of the bench's
# compile time (lmi_controller.cpp alone ~50 s with the sanitizers) and none of which a parser
# calls. A parser that starts to call into another file fails to link here, naming the symbol:
# add that file to its list.
set(B ${CMAKE_SOURCE_DIR}/bench)
add_library(scv_fuzz_common STATIC ${B}/common/src/config.cpp ${B}/common/src/csv.cpp ${B}/common/src/json.cpp
  ${B}/common/src/line_file.cpp)
target_include_directories(scv_fuzz_common PUBLIC ${B}/common/include)
target_link_libraries(scv_fuzz_common PUBLIC yaml-cpp)

add_library(scv_fuzz_model STATIC ${B}/model/src/params.cpp ${B}/model/src/cavity.cpp ${B}/model/src/input_schedule.cpp)
target_include_directories(scv_fuzz_model PUBLIC ${B}/model/include)
target_link_libraries(scv_fuzz_model PUBLIC scv_fuzz_common Eigen3::Eigen)

add_library(scv_fuzz_scenario STATIC
  ${B}/hil/src/scenario.cpp ${B}/hil/src/bench_settings.cpp ${B}/faults/src/detector_config.cpp
  ${B}/faults/src/fault_spec.cpp
  ${B}/control/src/controller_config.cpp)
target_include_directories(scv_fuzz_scenario PUBLIC
  ${B}/hil/include ${B}/faults/include ${B}/control/include ${B}/sdp/include)
target_compile_definitions(scv_fuzz_scenario PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
target_link_libraries(scv_fuzz_scenario PUBLIC scv_fuzz_model)

add_library(scv_fuzz_sdpa STATIC ${B}/sdp/src/sdpa_io.cpp ${B}/sdp/src/sdp_problem.cpp)
target_include_directories(scv_fuzz_sdpa PUBLIC ${B}/sdp/include)
target_link_libraries(scv_fuzz_sdpa PUBLIC Eigen3::Eigen)

add_library(scv_fuzz_can STATIC ${B}/can/src/dbc.cpp ${B}/can/src/candump_log.cpp)
target_include_directories(scv_fuzz_can PUBLIC ${B}/can/include)

set(SCV_FUZZ_TARGETS)
function(scv_add_fuzzer name lib)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE ${lib})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(SCV_FUZZ_TARGETS ${SCV_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()
scv_add_fuzzer(scenario scv_fuzz_scenario)
scv_add_fuzzer(vehicle scv_fuzz_model)
scv_add_fuzzer(sdpa scv_fuzz_sdpa)
scv_add_fuzzer(dbc scv_fuzz_can)
scv_add_fuzzer(candump scv_fuzz_can)
scv_add_fuzzer(simulate_csv scv_fuzz_model)
# `cmake --build build-fuzz --target fuzzers` builds these and their parsers, nothing else.
add_custom_target(fuzzers DEPENDS ${SCV_FUZZ_TARGETS})
