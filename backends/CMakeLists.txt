# Solver backends (rti/, ipopt/, altro/, nlopt/) arrive with their issues; until
# then the folder's target carries only its dependency edges.
add_library(ocplab_backends INTERFACE)
target_link_libraries(ocplab_backends INTERFACE ocplab_core ocplab_integrators)
