# scv_control: the Controller seam, the baseline, the paper's LMI controllers and the factory.
# Sources are globbed so that each controller is one file pair that needs no edit here.
file(GLOB SCV_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(scv_control STATIC ${SCV_CONTROL_SOURCES})
target_include_directories(scv_control PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_control PUBLIC scv_common scv_model scv_sdp Eigen3::Eigen yaml-cpp)
