add_library(ocplab_sim
  plant.cpp
  model_plant.cpp
  plant_cluster.cpp
  plant_verification.cpp
)
target_link_libraries(ocplab_sim PUBLIC ocplab_problems ocplab_integrators PRIVATE ocplab_warnings)

