add_library(ocplab_integrators
  rk4.cpp
  model_ode.cpp
  cvode.cpp
)
target_link_libraries(ocplab_integrators PUBLIC ocplab_core ocplab_sundials PRIVATE ocplab_warnings)
