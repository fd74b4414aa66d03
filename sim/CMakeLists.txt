add_library(ocplab_sim
  plant.cpp
  plant_cluster.cpp
  plant_verification.cpp
)
target_link_libraries(ocplab_sim PUBLIC ocplab_problems ocplab_integrators PRIVATE ocplab_warnings)

# The closed loop and the experiments (plant + NMPC controllers).
add_library(ocplab_closed_loop
  closed_loop.cpp
  experiment.cpp
)
target_link_libraries(ocplab_closed_loop PUBLIC ocplab_sim ocplab_backends ocplab_problems PRIVATE ocplab_warnings)
