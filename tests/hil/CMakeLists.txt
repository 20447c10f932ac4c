scv_add_gtest(hil_unit_tests
  SOURCES reference_test.cpp sensor_emulator_test.cpp actuator_model_test.cpp metrics_test.cpp scenario_test.cpp
  LIBS scv_hil)
# Closed loop with the nonlinear plant (a few seconds of simulated time in total).
scv_add_gtest(hil_loop_tests SOURCES inprocess_loop_test.cpp closed_loop_run_test.cpp LIBS scv_hil)
scv_add_gtest(scv_report_tests SOURCES report_test.cpp LIBS scv_hil)
