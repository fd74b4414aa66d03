add_library(ocplab_apps
  model_report.cpp
  commands.cpp
  verify_plant_command.cpp
  plan_command.cpp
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
target_link_libraries(ocplab PRIVATE ocplab_apps ocplab_warnings)
