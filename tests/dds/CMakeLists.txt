# Tests of the DDS bench: the helper library (unit) and `scvbench run` with the four service
# processes (integration; each test its own DDS domain 210..219 and run dir under build/test-runs).
scv_add_gtest(test_dds_lib SOURCES test_dds_lib.cpp LIBS scv_dds)

if(TARGET scv_hil)
  scv_add_gtest(test_bench_integration SOURCES test_bench_integration.cpp LIBS scv_hil scv_dds Threads::Threads
                LABELS integration)
  # scvbench and the services are defined after this directory (components services, cli come
  # later), so the build order is added once the whole tree is configured.
  # Faults wired into the services and the supervisor (tests/dds/test_fault_integration.cpp:
  # domains 220..230, run dirs under build/test-runs/faults).
  scv_add_gtest(test_fault_integration SOURCES test_fault_integration.cpp LIBS Threads::Threads
                LABELS integration)
  # Communication faults and sensor.latency in the running bench (tests/dds/test_comm_fault_integration.cpp:
  # domains 181..188, run dirs under build/test-runs/comm-faults).
  scv_add_gtest(test_comm_fault_integration SOURCES test_comm_fault_integration.cpp LIBS Threads::Threads
                LABELS integration)
  # Compute and process faults in lockstep (tests/dds/test_lockstep_process_faults.cpp: domains 161..169,
  # run dirs under build/test-runs/lockstep-process-faults).
  scv_add_gtest(test_lockstep_process_faults SOURCES test_lockstep_process_faults.cpp LIBS scv_dds Threads::Threads
                LABELS integration)
  # Detection and fail-safe wiring (tests/dds/test_detection_integration.cpp: domains 190..199,
  # run dirs under build/test-runs/detection).
  scv_add_gtest(test_detection_integration SOURCES test_detection_integration.cpp LIBS Threads::Threads
                LABELS integration)
  # The bench across network namespaces (tests/dds/test_multihost.cpp: domains 156..159, 170,
  # 173..175; run dirs under build/test-runs/multihost); serial: the namespaces are machine-wide.
  scv_add_gtest(test_multihost SOURCES test_multihost.cpp LIBS Threads::Threads LABELS multihost SERIAL)
  # Recordings and verdict under abnormal ends: kill -9, a full tmpfs, a stopped mpc
  # (tests/dds/test_recording_integration.cpp: domains 140..147, run dirs under build/test-runs/recording).
  scv_add_gtest(test_recording_integration SOURCES test_recording_integration.cpp LIBS Threads::Threads
                LABELS integration)
  # DDS Security: the keystore, its checks, the secured bench (tests/dds/test_security.cpp: domains
  # 176..179, keystores and run dirs under build/test-runs/security).
  if(TARGET scv_supervisor)
    find_package(OpenSSL REQUIRED)
    scv_add_gtest(test_security SOURCES test_security.cpp LIBS scv_supervisor OpenSSL::Crypto Threads::Threads
                  LABELS security integration)
  endif()
  function(scv_dds_integration_deps)
    foreach(t scvbench scv-plant scv-sensor-emulator scv-mpc scv-actuator-gateway)
      if(TARGET ${t})
        add_dependencies(test_bench_integration ${t})
        add_dependencies(test_fault_integration ${t})
        add_dependencies(test_detection_integration ${t})
        add_dependencies(test_comm_fault_integration ${t})
        add_dependencies(test_lockstep_process_faults ${t})
        add_dependencies(test_multihost ${t})
        add_dependencies(test_recording_integration ${t})
        if(TARGET test_security)
          add_dependencies(test_security ${t})
        endif()
      endif()
    endforeach()
  endfunction()
  cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL scv_dds_integration_deps)
endif()
