add_library(ocplab_core
  status.cpp
  validation.cpp
  manifold.cpp
  function.cpp
  model.cpp
  derivative_check.cpp
  nlp.cpp
  ocp.cpp
  costs.cpp
  option_table.cpp
  dense_kernels.cpp
)
target_include_directories(ocplab_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ocplab_core PUBLIC Eigen3::Eigen PRIVATE ocplab_warnings)
