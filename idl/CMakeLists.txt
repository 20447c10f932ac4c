# scv_dds: the bench's typed topics (generated from scv_bench.idl by fastddsgen at build time) and
# the DDS helper library in bench/dds (participant/reader/writer wrappers, lockstep protocol,
# recorder CSV format, domain leases, process supervision, real-time timer, service plumbing). The
# transport only: what runs a bench on it (the run supervisor) is scv_supervisor (bench/supervisor).
find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(SCV_IDL ${CMAKE_CURRENT_SOURCE_DIR}/scv_bench.idl)
set(SCV_IDL_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(SCV_IDL_GENERATED
  ${SCV_IDL_OUT}/scv_bench.h ${SCV_IDL_OUT}/scv_bench.cxx
  ${SCV_IDL_OUT}/scv_benchPubSubTypes.h ${SCV_IDL_OUT}/scv_benchPubSubTypes.cxx)
# -replace: without it fastddsgen silently keeps stale files from an older IDL.
add_custom_command(
  OUTPUT ${SCV_IDL_GENERATED}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${SCV_IDL_OUT}
  COMMAND ${FASTDDSGEN} -replace -cs -d ${SCV_IDL_OUT} ${SCV_IDL}
  DEPENDS ${SCV_IDL}
  COMMENT "fastddsgen scv_bench.idl"
  VERBATIM)

set(SCV_DDS_DIR ${CMAKE_SOURCE_DIR}/bench/dds)
file(GLOB SCV_DDS_SOURCES CONFIGURE_DEPENDS ${SCV_DDS_DIR}/src/*.cpp)
add_library(scv_dds STATIC ${SCV_IDL_GENERATED} ${SCV_DDS_SOURCES})
target_include_directories(scv_dds PUBLIC ${SCV_IDL_OUT} ${SCV_DDS_DIR}/include)
target_link_libraries(scv_dds PUBLIC scv_common fastrtps fastcdr Threads::Threads)
target_compile_definitions(scv_dds PRIVATE
  SCV_DEFAULT_QOS_FILE="${CMAKE_SOURCE_DIR}/config/qos/scv_bench_qos.xml")
# Generated code is not ours to warn about.
set_source_files_properties(${SCV_IDL_OUT}/scv_bench.cxx ${SCV_IDL_OUT}/scv_benchPubSubTypes.cxx
  PROPERTIES COMPILE_OPTIONS "-w")
