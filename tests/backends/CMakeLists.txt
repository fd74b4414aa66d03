ocplab_add_test(test_backends
  SOURCES test_ipopt.cpp
  LIBS ocplab_backends)
