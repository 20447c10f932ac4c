scv_add_gtest(hil_unit_tests
  SOURCES reference_test.cpp sensor_emulator_test.cpp actuator_model_test.cpp metrics_test.cpp scenario_test.cpp
  LIBS scv_hil)
