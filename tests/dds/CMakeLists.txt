# Tests of the DDS bench: the helper library (unit) and `scvbench run` with the four service
# processes (integration; each test its own DDS domain 210..219 and run dir under build/test-runs).
scv_add_gtest(test_dds_lib SOURCES test_dds_lib.cpp LIBS scv_dds)
if(TARGET scv-plant AND TARGET scvbench)
  scv_add_gtest(test_bench_integration SOURCES test_bench_integration.cpp LIBS Threads::Threads
                LABELS integration)
  add_dependencies(test_bench_integration scvbench scv-plant scv-sensor-emulator scv-mpc scv-actuator-gateway)
endif()
