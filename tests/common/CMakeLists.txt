scv_add_gtest(scv_common_tests SOURCES test_config.cpp test_csv.cpp test_json.cpp LIBS scv_common)
