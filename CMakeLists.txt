# supercav-bench: HIL test bench for the predictive control of a supercavitating vehicle.
cmake_minimum_required(VERSION 3.25)
project(supercav_bench VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
# Every executable (services, scvbench, tests, benchmarks) lands in build/bin.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

enable_testing()
include(GoogleTest)

# The project is split in components so that one can be configured alone while others are
# being worked on: cmake -DSCV_COMPONENTS="common;model" ...  Order matters (dependencies first).
set(SCV_ALL_COMPONENTS common model sdp control hil can faults dds services cli)
# cli must stay last: it links whichever component libraries exist.
set(SCV_COMPONENTS "${SCV_ALL_COMPONENTS}" CACHE STRING "components to build")

# Source and config locations known to tests and binaries at build time.
set(SCV_SOURCE_DIR ${CMAKE_SOURCE_DIR})
set(SCV_CONFIG_DIR ${CMAKE_SOURCE_DIR}/config)

# scv_add_gtest(name SOURCES ... LIBS ... [LABELS ...]): one gtest executable, its tests in ctest.
function(scv_add_gtest name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SCV_SOURCE_DIR="${SCV_SOURCE_DIR}" SCV_CONFIG_DIR="${SCV_CONFIG_DIR}"
    SCV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set(labels unit)
  if(T_LABELS)
    set(labels ${T_LABELS})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${labels}")
endfunction()

foreach(comp ${SCV_COMPONENTS})
  if(comp STREQUAL "dds")
    set(dir idl)
  elseif(comp STREQUAL "services")
    set(dir services)
  else()
    set(dir bench/${comp})
  endif()
  if(EXISTS ${CMAKE_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
  if(EXISTS ${CMAKE_SOURCE_DIR}/tests/${comp}/CMakeLists.txt)
    add_subdirectory(tests/${comp})
  endif()
endforeach()
