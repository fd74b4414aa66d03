add_library(ocplab_integrators
  rk4.cpp
  cvode.cpp
)
target_link_libraries(ocplab_integrators PUBLIC ocplab_core ocplab_sundials PRIVATE ocplab_warnings)
