include(GNUInstallDirs)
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
  time_scaling.cpp
  option_table.cpp
  dense_kernels.cpp
  interrupt.cpp
)
target_include_directories(ocplab_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/ocplab>)
target_link_libraries(ocplab_core PUBLIC Eigen3::Eigen PRIVATE ocplab_warnings)
# The instruction set is part of the ABI of the headers (Eigen's fixed-size types and
# their alignment): a project using the installed package compiles with the same -march.
if(OCPLAB_MARCH)
  target_compile_options(ocplab_core INTERFACE $<INSTALL_INTERFACE:-march=${OCPLAB_MARCH}>)
endif()
