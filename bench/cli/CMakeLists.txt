# scvbench: main.cpp plus one file per subcommand, named <component>_<command>.cpp and compiled in
# only when that component's library target exists (so partial configurations still build).
# The dds commands (run, up, down, perf) and the live transport of inject/clear need the run
# supervisor (scv_supervisor): without it they are left out, and inject/clear then only validate
# (their __has_include of the live bench is false). The dashboard (dashboard_dashboard.cpp, and
# `up --dashboard`) needs scv_dashboard.
set(SCV_CLI_SOURCES main.cpp)
set(SCV_CLI_LIBS)
foreach(pair "common:scv_common" "model:scv_model" "sdp:scv_sdp" "control:scv_control" "hil:scv_hil"
             "can:scv_can" "faults:scv_faults" "dds:scv_supervisor" "dashboard:scv_dashboard")
  string(REPLACE ":" ";" pl ${pair})
  list(GET pl 0 comp)
  list(GET pl 1 lib)
  list(SUBLIST pl 1 -1 needed)
  set(available TRUE)
  foreach(t ${needed})
    if(NOT TARGET ${t})
      set(available FALSE)
    endif()
  endforeach()
  if(available)
    file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${comp}_*.cpp)
    list(APPEND SCV_CLI_SOURCES ${srcs})
    list(APPEND SCV_CLI_LIBS ${lib})
  endif()
endforeach()
add_executable(scvbench ${SCV_CLI_SOURCES})
target_include_directories(scvbench PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(scvbench PRIVATE ${SCV_CLI_LIBS} Threads::Threads)
target_compile_definitions(scvbench PRIVATE SCV_SOURCE_DIR="${SCV_SOURCE_DIR}"
  SCV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
