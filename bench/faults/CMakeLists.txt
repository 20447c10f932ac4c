# scv_faults: fault model, schedule, appliers, detectors (with the mpc's one-step prediction for
# its residual check, on scv_model) and ledger. Plain library (no DDS): the tick classes of scv_hil
# own its appliers and detectors, the run supervisor its process faults and ledger.
add_library(scv_faults STATIC
  src/fault_spec.cpp src/fault_schedule.cpp src/appliers.cpp src/ledger.cpp src/detectors.cpp src/fault_cli.cpp
  src/detector_config.cpp src/structured_residual.cpp)
target_include_directories(scv_faults PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_faults PUBLIC scv_model scv_common yaml-cpp)

# Per-call cost of appliers and detectors (docs/faults.md, "Performance").
add_executable(scv_bench_faults bench_faults.cpp)
target_link_libraries(scv_bench_faults PRIVATE scv_faults benchmark::benchmark)

# Per-step cost of the mpc's residual check (one-step prediction and ResidualMonitor).
add_executable(scv_bench_residual bench_residual.cpp)
target_link_libraries(scv_bench_residual PRIVATE scv_faults benchmark::benchmark)
