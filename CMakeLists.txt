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

# SCV_FUZZ=ON (with clang++): the libFuzzer targets of tests/fuzz instead of the tests, everything
# compiled with coverage, AddressSanitizer and UndefinedBehaviorSanitizer (any report aborts: it is
# a finding). Only the components the parsers live in are configured, and the target `fuzzers`
# builds none of their libraries (tests/fuzz compiles the parsers' own sources); deploy/fuzz.sh
# builds it into build-fuzz/ (docs/fuzzing.md).
option(SCV_FUZZ "build the libFuzzer targets (tests/fuzz) instead of the bench and its tests" OFF)
if(SCV_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SCV_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ "
                        "-DCMAKE_C_COMPILER=clang (got ${CMAKE_CXX_COMPILER_ID})")
  endif()
  # -O1 after the build type's flags: fast enough to fuzz, asserts kept (Debug has no NDEBUG).
  add_compile_options(-O1 -g -fno-omit-frame-pointer -fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)

enable_testing()
include(GoogleTest)

# The project is split in components so that one can be configured alone while others are
# being worked on: cmake -DSCV_COMPONENTS="common;model" ...  They are configured in this order
# (dependencies first), whatever the order given in SCV_COMPONENTS; see docs/architecture.md.
set(SCV_ALL_COMPONENTS common model sdp control faults hil can dds supervisor dashboard services cli)
# "all" (the default) follows SCV_ALL_COMPONENTS, so a build directory picks up a new component.
set(SCV_COMPONENTS "all" CACHE STRING "components to build (all, or a list)")
if(SCV_COMPONENTS STREQUAL "all")
  set(SCV_COMPONENTS ${SCV_ALL_COMPONENTS})
  if(SCV_FUZZ)  # the parsers' libraries: no DDS, no services
    set(SCV_COMPONENTS common model sdp control faults hil can)
  endif()
endif()
# What each component needs (a configuration without them stops here, naming what is missing).
# dds is the transport library alone; supervisor (scvbench run/up/down/perf and the live transport
# of inject/clear) joins it to hil and faults. services need dds, hil, faults; cli links whatever
# exists.
set(SCV_NEEDS_model common)
set(SCV_NEEDS_sdp "")
set(SCV_NEEDS_control common model sdp)
set(SCV_NEEDS_faults common model)
set(SCV_NEEDS_hil common model sdp control faults)
set(SCV_NEEDS_can "")
set(SCV_NEEDS_dds "")
set(SCV_NEEDS_supervisor common model sdp control faults hil dds)
set(SCV_NEEDS_dashboard common model sdp control faults hil dds supervisor)
set(SCV_NEEDS_services common model sdp control faults hil dds)
set(SCV_NEEDS_cli common)
foreach(comp ${SCV_COMPONENTS})
  if(NOT comp IN_LIST SCV_ALL_COMPONENTS)
    message(FATAL_ERROR "SCV_COMPONENTS: unknown component '${comp}' (components: ${SCV_ALL_COMPONENTS})")
  endif()
  foreach(need ${SCV_NEEDS_${comp}})
    if(NOT need IN_LIST SCV_COMPONENTS)
      message(FATAL_ERROR "SCV_COMPONENTS: component '${comp}' needs component '${need}', which is not in "
                          "SCV_COMPONENTS=\"${SCV_COMPONENTS}\" (add it, or leave '${comp}' out)")
    endif()
  endforeach()
endforeach()

# Source and config locations known to tests and binaries at build time.
set(SCV_SOURCE_DIR ${CMAKE_SOURCE_DIR})
set(SCV_CONFIG_DIR ${CMAKE_SOURCE_DIR}/config)

# scv_add_gtest(name SOURCES ... LIBS ... [LABELS a b ...]): one gtest executable, its tests in
# ctest with the given labels (default: unit). The labels are set after discovery, from the test
# list gtest_discover_tests leaves in the ctest scripts: passed through its PROPERTIES, a list of
# two labels would be split into two property arguments.
function(scv_add_gtest name)
  cmake_parse_arguments(T "SERIAL" "" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SCV_SOURCE_DIR="${SCV_SOURCE_DIR}" SCV_CONFIG_DIR="${SCV_CONFIG_DIR}"
    SCV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
  set(labels unit)
  if(T_LABELS)
    set(labels ${T_LABELS})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 TEST_LIST ${name}_TESTS)
  # read by ctest after the discovery script (TEST_INCLUDE_FILES are included in order)
  set(label_script ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  set(serial "")
  if(T_SERIAL)  # tests that share one machine-wide resource (the multi-host namespaces)
    set(serial " RUN_SERIAL TRUE")
  endif()
  file(WRITE ${label_script}
       "foreach(t IN LISTS ${name}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\"${serial})\nendforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${label_script})
endfunction()

# Every component's libraries first, then the tests (so that a test directory sees every library
# target of the configuration, e.g. tests/faults the HIL library configured after faults).
set(SCV_TEST_DIRS)
foreach(comp ${SCV_ALL_COMPONENTS})
  if(NOT comp IN_LIST SCV_COMPONENTS)
    continue()
  endif()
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
    list(APPEND SCV_TEST_DIRS tests/${comp})
  endif()
endforeach()
if(SCV_FUZZ)
  add_subdirectory(tests/fuzz)
else()
  foreach(dir ${SCV_TEST_DIRS})
    add_subdirectory(${dir})
  endforeach()
endif()
