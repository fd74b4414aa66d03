ocplab_add_test(test_integrators
  SOURCES test_rk4.cpp test_cvode.cpp
  LIBS ocplab_integrators)
