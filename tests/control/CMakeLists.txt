scv_add_gtest(control_baseline_tests
  SOURCES riccati_test.cpp baseline_test.cpp factory_test.cpp
  LIBS scv_control scv_common)
