scv_add_gtest(scv_common_tests SOURCES test_config.cpp test_csv.cpp test_json.cpp test_line_file.cpp test_run_dir.cpp
              LIBS scv_common)

# The sources follow .clang-format (deploy/check-format.sh --fix formats them).
add_test(NAME source_format COMMAND ${SCV_SOURCE_DIR}/deploy/check-format.sh)
set_tests_properties(source_format PROPERTIES LABELS unit)
