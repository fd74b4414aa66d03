add_library(ocplab_problems
  freeflyer/vehicle.cpp
  freeflyer/assembly.cpp
  freeflyer/configurations.cpp
  freeflyer/rigid_transform.cpp
  freeflyer/freeflyer_model.cpp
  freeflyer/rotor_aero.cpp
)
target_link_libraries(ocplab_problems PUBLIC ocplab_core ocplab_integrators PRIVATE ocplab_warnings)
