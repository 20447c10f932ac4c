# scv_model: the vehicle model (parameters, cavity, planing force, nonlinear delay dynamics, the
# DDE RK4 integrator, the LPV polytope and its discretisation, trim). Plain library: Eigen + scv_common.
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
add_library(scv_model STATIC
  src/params.cpp src/cavity.cpp src/planing.cpp src/dynamics.cpp src/lpv.cpp src/plant.cpp src/trim.cpp
  src/input_schedule.cpp)
target_include_directories(scv_model PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_model PUBLIC scv_common Eigen3::Eigen PRIVATE PkgConfig::IPOPT)

# Integrator throughput (simulated seconds per wall second), reported in docs/performance.md.
add_executable(scv_bench_integrator bench_integrator.cpp)
target_link_libraries(scv_bench_integrator PRIVATE scv_model benchmark::benchmark)
