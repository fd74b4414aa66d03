add_library(ocplab_apps
  model_report.cpp
  commands.cpp
  verify_plant_command.cpp
  attitude_command.cpp
  plan_command.cpp
  compare_command.cpp
  qp_output.cpp
  qp_command.cpp
  run_command.cpp
  montecarlo_command.cpp
  report_command.cpp
  sweep_command.cpp
  tune_command.cpp
)
target_link_libraries(ocplab_apps PUBLIC ocplab_control ocplab_sim ocplab_backends ocplab_qp ocplab_problems nlohmann_json::nlohmann_json CLI11::CLI11
                      PRIVATE ocplab_warnings)

add_executable(ocplab main.cpp)
target_compile_definitions(ocplab PRIVATE OCPLAB_VERSION="${PROJECT_VERSION}")
# `ocplab --version` names the git commit it was built from (version_info.cmake).
add_custom_target(ocplab_version_info
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/version_info.hpp
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version_info.cmake
  BYPRODUCTS ${CMAKE_CURRENT_BINARY_DIR}/version_info.hpp
  COMMENT "ocplab: git commit for --version")
add_dependencies(ocplab ocplab_version_info)
target_include_directories(ocplab PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ocplab PRIVATE ocplab_apps ocplab_warnings)
