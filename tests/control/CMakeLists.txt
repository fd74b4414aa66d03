ocplab_add_test(test_control
  SOURCES test_mpc.cpp test_closed_loop.cpp test_model_flight.cpp
  LIBS ocplab_control)
