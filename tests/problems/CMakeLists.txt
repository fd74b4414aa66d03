ocplab_add_test(test_problems
  SOURCES test_vehicle.cpp test_assembly.cpp test_model_audit.cpp test_freeflyer_model.cpp test_freeflyer_costs.cpp test_rigid_transform.cpp test_rotor_aero.cpp test_planar.cpp test_cartpole.cpp test_car.cpp test_quadrotor.cpp test_chain.cpp test_scenario.cpp test_assembly_yaml.cpp
  LIBS ocplab_problems)
