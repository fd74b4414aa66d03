ocplab_add_test(test_apps
  SOURCES test_model_report.cpp test_cli.cpp test_qp_command.cpp test_run_command.cpp test_montecarlo.cpp test_sweep.cpp test_cli_reference.cpp test_planar_cli.cpp test_tune.cpp test_cli_soft.cpp test_compare.cpp test_attitude_command.cpp test_free_time_cli.cpp
  LIBS ocplab_apps)
target_compile_definitions(test_apps PRIVATE OCPLAB_CLI="$<TARGET_FILE:ocplab>"
                                            OCPLAB_TEST_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                            OCPLAB_TEST_VERSION="${PROJECT_VERSION}")
add_dependencies(test_apps ocplab ocplab_version_info)
# version_info.hpp: the commit the binary under test was built from (apps/version_info.cmake).
target_include_directories(test_apps PRIVATE ${PROJECT_BINARY_DIR}/apps)
