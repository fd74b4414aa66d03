# The control layer: the NMPC controller and its schemes, the closed loop, the
# experiments built from scenarios, the plan cache, Monte Carlo, sweep and tune drivers
# and their result files.  Library code that the CLI (apps/) only parses and prints for.
add_library(ocplab_control STATIC
  mpc_controller.cpp
  baseline.cpp
  tracking.cpp
  closed_loop.cpp
  sensing.cpp
  experiment.cpp
  online_planner.cpp
  freeflyer_flight.cpp
  model_flight.cpp
  run_files.cpp
  plan_output.cpp
  plan_cache.cpp
  run_output.cpp
  process_pool.cpp
  montecarlo.cpp
  shard.cpp
  csv.cpp
  compare.cpp
  sweep.cpp
  tune.cpp
)
target_link_libraries(ocplab_control
  PUBLIC ocplab_sim ocplab_backends ocplab_nlopt ocplab_problems nlohmann_json::nlohmann_json
  PRIVATE ocplab_warnings)
