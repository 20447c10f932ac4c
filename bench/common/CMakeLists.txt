# scv_common: config loading/validation (yaml-cpp), deterministic CSV and ordered JSON output.
# Plain library: no DDS, no Eigen; every other component may depend on it.
add_library(scv_common STATIC src/config.cpp src/csv.cpp src/json.cpp src/line_file.cpp src/run_dir.cpp)
target_include_directories(scv_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_common PUBLIC yaml-cpp)
