# scv_control: the Controller seam, the baseline, the paper's LMI controllers and the factory.
# Sources are globbed so that each controller is one file pair that needs no edit here.
file(GLOB SCV_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(scv_control STATIC ${SCV_CONTROL_SOURCES})
target_include_directories(scv_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_control PUBLIC scv_common scv_model scv_sdp Eigen3::Eigen yaml-cpp)
# nmpc solves its NLP with Ipopt (nmpc_controller.cpp).
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
target_link_libraries(scv_control PRIVATE PkgConfig::IPOPT)

# Benchmark: the LMI controller's per-step solve time over the 1 m step, ours vs CSDP on the same
# instances (docs/solver.md). Beside the controller it drives; its name keeps the sdp prefix
# (docs and users call build/bin/bench_sdp_lmi_step).
if(TARGET scv_sdp_csdp)
  add_executable(bench_sdp_lmi_step bench_lmi_step.cpp)
  target_link_libraries(bench_sdp_lmi_step PRIVATE scv_control scv_model scv_common scv_sdp_csdp)
  target_compile_definitions(bench_sdp_lmi_step PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
endif()

# Ipopt on the lmpc controller's QPs (dense_qp.hpp): the independent reference of the tests and the
# benchmark only (lmpc itself uses qp::solve).
add_library(scv_qp_ipopt STATIC qp_ipopt/src/qp_ipopt.cpp)
target_include_directories(scv_qp_ipopt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/qp_ipopt/include)
target_link_libraries(scv_qp_ipopt PUBLIC scv_control PRIVATE PkgConfig::IPOPT)

# Benchmark: lmpc's per-step solve time over the 1 m step, ours vs Ipopt on the same QPs.
add_executable(bench_lmpc_step bench_lmpc_step.cpp)
target_link_libraries(bench_lmpc_step PRIVATE scv_qp_ipopt scv_control scv_model scv_common)
target_compile_definitions(bench_lmpc_step PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")

# Benchmark: nmpc's per-step solve time and Ipopt iterations over the 1 m step (docs/nmpc.md).
add_executable(bench_nmpc_step bench_nmpc_step.cpp)
target_link_libraries(bench_nmpc_step PRIVATE scv_control scv_model scv_common)
target_compile_definitions(bench_nmpc_step PRIVATE SCV_CONFIG_DIR="${SCV_CONFIG_DIR}")
