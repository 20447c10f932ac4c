# Unit tests of the supervisor's parts that need no running bench: the bench map, the fault
# command on the wire, the summary's metrics of a recording.
scv_add_gtest(supervisor_unit_tests SOURCES test_supervisor.cpp LIBS scv_supervisor)
