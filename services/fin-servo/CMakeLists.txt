# scv-fin-servo: the fin servo emulator on the CAN bus (stands in for the actuator hardware).
add_executable(scv-fin-servo main.cpp fin_servo_service.cpp)
target_link_libraries(scv-fin-servo PRIVATE scv_can yaml-cpp)
target_compile_definitions(scv-fin-servo PRIVATE SCV_SOURCE_DIR="${SCV_SOURCE_DIR}")
