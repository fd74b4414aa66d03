ocplab_add_test(test_control
  SOURCES test_mpc.cpp test_closed_loop.cpp test_model_flight.cpp test_plan_cache.cpp test_option_docs.cpp test_soft_constraints.cpp
          test_interruption.cpp test_online_planning.cpp test_assembly_flight.cpp test_baseline.cpp test_sensing.cpp
  LIBS ocplab_control)
target_compile_definitions(test_control PRIVATE OCPLAB_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
