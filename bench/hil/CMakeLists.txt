# scv_hil: the plain HIL libraries (scenario, reference, sensor emulator, actuator model, metrics,
# in-process closed loop). No DDS: the services are thin adapters around these. The in-process loop
# screens its samples with the mpc's validator (scv_faults), so both benches apply one rule.
file(GLOB SCV_HIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(scv_hil STATIC ${SCV_HIL_SOURCES})
target_include_directories(scv_hil PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_hil PUBLIC scv_control scv_model scv_faults scv_common Eigen3::Eigen yaml-cpp)
target_compile_definitions(scv_hil PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

# Per-call costs and in-process loop speed, reported in docs/hil.md.
add_executable(scv_bench_hil bench_hil.cpp)
target_link_libraries(scv_bench_hil PRIVATE scv_hil benchmark::benchmark)
target_compile_definitions(scv_bench_hil PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

# Benchmark: the constrained lmi-fcv's per-step solve over hil-step.yaml, ours vs CSDP on the same
# SDPs (docs/performance.md, "Constrained LMI").
if(TARGET scv_sdp_csdp)
  add_executable(bench_lmi_constrained bench_lmi_constrained.cpp)
  target_link_libraries(bench_lmi_constrained PRIVATE scv_hil scv_control scv_sdp_csdp)
  target_compile_definitions(bench_lmi_constrained PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
endif()
