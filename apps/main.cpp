// The ocplab command-line tool.
#include <CLI/CLI.hpp>
#include <iostream>

#include "apps/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ocplab: optimal control and NMPC of free-flying robots"};
  app.require_subcommand(1);
  ocplab::apps::register_model_command(app);
  ocplab::apps::register_verify_plant_command(app);
  ocplab::apps::register_plan_command(app);
  ocplab::apps::register_qp_command(app);
  ocplab::apps::register_run_command(app);
  ocplab::apps::register_montecarlo_command(app);
  ocplab::apps::register_report_command(app);
  ocplab::apps::register_sweep_commands(app);
  ocplab::apps::register_tune_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return ocplab::apps::last_exit_code();
}
