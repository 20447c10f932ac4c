scv_add_gtest(scv_model_tests
  SOURCES test_params.cpp test_lpv.cpp test_dynamics.cpp test_discretize.cpp test_integrator.cpp
          test_plant.cpp test_trim.cpp test_frozen_lpv.cpp
  LIBS scv_model)

# End-to-end tests of `scvbench simulate`, when the cli component is configured (scvbench is
# defined later in the component order; the dependency is resolved at generate time).
if("cli" IN_LIST SCV_COMPONENTS)
  scv_add_gtest(scv_model_cli_tests SOURCES test_simulate_cli.cpp LIBS scv_model LABELS integration)
  add_dependencies(scv_model_cli_tests scvbench)
endif()
