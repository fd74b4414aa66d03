ocplab_add_test(test_sim
  SOURCES test_plant.cpp test_plant_verification.cpp test_shaft_energy.cpp
  LIBS ocplab_sim)

