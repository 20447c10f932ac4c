# scv_sdp: solver-independent SDP/LMI layer (LmiProblem, SDPA .dat-s I/O) and the production
# interior-point solver. No DDS, no CSDP: the reference solver lives in scv_sdp_csdp (tests, bench).
add_library(scv_sdp STATIC
  src/sdp_problem.cpp
  src/sdpa_io.cpp
  src/lmi_problem.cpp
  src/ipm_solver.cpp
  src/ipm_prepare.cpp
  src/ipm_operator.cpp
  src/ipm_start.cpp
  src/ipm_residuals.cpp
  src/ipm_termination.cpp
  src/ipm_schur.cpp
  src/ipm_direction.cpp
  src/ipm_step.cpp
  src/ipm_update.cpp
  src/small_dense.cpp
  src/arrow_compression.cpp
  src/ipm_lanes_portable.cpp)
target_include_directories(scv_sdp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The IPM's lane kernels and the Eigen-free dense kernels a second time with AVX (no FMA: bitwise
# the portable build's results), chosen at run time on CPUs that have it (src/ipm_lanes.hpp,
# src/small_dense_avx.hpp).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(scv_sdp PRIVATE src/ipm_lanes_avx.cpp src/small_dense_avx.cpp)
  set_source_files_properties(src/ipm_lanes_avx.cpp src/small_dense_avx.cpp
                              PROPERTIES COMPILE_OPTIONS "-mavx;-mno-fma;-ffp-contract=off")
  target_compile_definitions(scv_sdp PRIVATE SCV_SDP_AVX_LANES)
endif()
target_link_libraries(scv_sdp PUBLIC Eigen3::Eigen)

# CSDP (Debian libsdp-dev) as an independent reference solver, only for tests and benchmarks.
find_path(CSDP_INCLUDE_DIR csdp/declarations.h)
find_library(CSDP_LIBRARY NAMES libsdp.a sdp)
find_package(LAPACK)
if(CSDP_INCLUDE_DIR AND CSDP_LIBRARY AND LAPACK_FOUND)
  add_library(scv_sdp_csdp STATIC src/csdp_reference.cpp)
  target_include_directories(scv_sdp_csdp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_include_directories(scv_sdp_csdp PRIVATE ${CSDP_INCLUDE_DIR}/csdp)
  target_compile_definitions(scv_sdp_csdp PRIVATE NOSHORTS)
  target_link_libraries(scv_sdp_csdp PUBLIC scv_sdp ${CSDP_LIBRARY} ${LAPACK_LIBRARIES} m)
else()
  message(WARNING "CSDP (libsdp-dev) not found: SDP reference tests and benchmarks are not built")
endif()
