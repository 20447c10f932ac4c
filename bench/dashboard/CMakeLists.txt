# scv_dashboard: the live bench view of `scvbench dashboard` and `scvbench up --dashboard`: an HTTP
# server (cpp-httplib, Debian libcpp-httplib-dev: Debian builds it as a shared library whose ABI
# depends on the defines its pkg-config file gives, so it is found through pkg-config, not as a
# bare header) on the bench's topics. The page (web/) is served from the source tree, so it needs
# no build step.
pkg_check_modules(SCV_HTTPLIB IMPORTED_TARGET GLOBAL cpp-httplib)
if(NOT SCV_HTTPLIB_FOUND)
  message(FATAL_ERROR "component 'dashboard' needs cpp-httplib (pkg-config cpp-httplib not found): install "
                      "Debian's libcpp-httplib-dev (deploy/install-deps.sh), or leave 'dashboard' out of "
                      "SCV_COMPONENTS")
endif()
add_library(scv_dashboard STATIC src/dashboard.cpp)
target_include_directories(scv_dashboard PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(scv_dashboard PUBLIC scv_supervisor PRIVATE PkgConfig::SCV_HTTPLIB Threads::Threads)
target_compile_definitions(scv_dashboard PRIVATE SCV_SOURCE_DIR="${SCV_SOURCE_DIR}")
