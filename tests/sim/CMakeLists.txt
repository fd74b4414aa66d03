ocplab_add_test(test_sim
  SOURCES test_plant.cpp test_plant_verification.cpp
  LIBS ocplab_sim)

ocplab_add_test(test_closed_loop
  SOURCES test_closed_loop.cpp
  LIBS ocplab_closed_loop)
