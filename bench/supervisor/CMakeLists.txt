# scv_supervisor: the run supervisor of `scvbench run` / `up` and the live bench of `up`, `inject`,
# `clear` and `down`. It joins the DDS transport (scv_dds) to the plain libraries: the scenario
# and metrics (scv_hil), the faults' validation, process faults and ledger (scv_faults).
add_library(scv_supervisor STATIC
  src/run_bench.cpp src/startup.cpp src/session.cpp src/lockstep_driver.cpp src/realtime_driver.cpp
  src/recorder.cpp src/summary.cpp src/live_bench.cpp src/placement.cpp src/remote_hosts.cpp src/security.cpp)
target_include_directories(scv_supervisor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# libcrypto: the keystore of DDS Security is written and checked with the OpenSSL that Fast DDS's
# security plugins use
find_package(OpenSSL REQUIRED)
target_link_libraries(scv_supervisor PUBLIC scv_dds scv_hil scv_faults scv_common yaml-cpp PRIVATE OpenSSL::Crypto)
