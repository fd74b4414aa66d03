ocplab_add_test(test_core
  SOURCES test_dual.cpp test_quaternion.cpp test_attitude_error.cpp test_model.cpp test_derivative_check.cpp
          test_validation.cpp test_status.cpp test_costs.cpp test_option_table.cpp test_dense_kernels.cpp
  LIBS ocplab_core)
