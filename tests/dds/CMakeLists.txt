# Tests of the DDS bench: the helper library (unit) and the multi-process runs (integration).
scv_add_gtest(test_dds_lib SOURCES test_dds_lib.cpp LIBS scv_dds)
if(TARGET scvbench_integration_deps)
endif()
