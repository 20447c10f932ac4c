# The live bench view against a real `scvbench up` bench (real time): its HTTP endpoints with
# httplib's client, and the page in headless Chromium (tests/dashboard/test_dashboard.cpp: DDS
# domain 199, so they run serially; run dirs and screenshots under build/test-runs/dashboard).
# Without chromium the bench still configures and builds; the page tests then fail, naming it.
find_program(SCV_CHROMIUM chromium)
if(NOT SCV_CHROMIUM)
  message(WARNING "chromium not found: the DashboardPage tests will fail until it is installed (deploy/install-deps.sh)")
  set(SCV_CHROMIUM "/usr/bin/chromium")
endif()
scv_add_gtest(test_dashboard SOURCES test_dashboard.cpp LIBS PkgConfig::SCV_HTTPLIB Threads::Threads LABELS dashboard SERIAL)
target_include_directories(test_dashboard PRIVATE ${CMAKE_SOURCE_DIR}/tests/dds)
target_compile_definitions(test_dashboard PRIVATE SCV_CHROMIUM="${SCV_CHROMIUM}")
function(scv_dashboard_test_deps)
  foreach(t scvbench scv-plant scv-sensor-emulator scv-mpc scv-actuator-gateway)
    if(TARGET ${t})
      add_dependencies(test_dashboard ${t})
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL scv_dashboard_test_deps)
