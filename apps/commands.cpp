#include "apps/commands.hpp"

#include <algorithm>
#include <iostream>

#include "apps/command_support.hpp"
#include "apps/model_report.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {

void register_commands(CLI::App& app) {
  register_model_command(app);
  register_verify_plant_command(app);
  register_attitude_errors_command(app);
  register_plan_command(app);
  register_compare_commands(app);
  register_qp_command(app);
  register_run_command(app);
  register_montecarlo_commands(app);
  register_report_command(app);
  register_sweep_commands(app);
  register_tune_command(app);
}

int run_model(const ModelArgs& args) {
  return run_guarded([&] {
    const ModelDescription d = describe_model(args.configuration);
    std::cout << (args.json ? d.json.dump(2) + "\n" : d.text);
    return 0;
  });
}

void register_model_command(CLI::App& app) {
  add_command(app, "model",
              "Derived model of a configuration (mass, CoM, inertia, actuation matrices) or of a scenario's model",
              run_model, [](CLI::App& cmd, ModelArgs& args) {
                cmd.add_option("configuration", args.configuration,
                               "single | payload | formation, or a scenario (file or shipped name)")
                    ->required();
                cmd.add_flag("--json", args.json, "Print JSON instead of text");
              });
}

}  // namespace ocplab::apps
