#include "apps/commands.hpp"

#include <algorithm>
#include <iostream>

#include "apps/command_support.hpp"
#include "apps/model_report.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {
namespace {
int g_exit_code = 0;
}  // namespace

void set_exit_code(int code) { g_exit_code = code; }

int last_exit_code() { return g_exit_code; }

void register_model_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "model", "Derived model of a configuration (mass, CoM, inertia, actuation matrices) or of a scenario's model");
  static std::string configuration;
  static bool json = false;
  cmd->add_option("configuration", configuration,
                  "single | payload | formation, or a scenario (file or shipped name)")
      ->required();
  cmd->add_flag("--json", json, "Print JSON instead of text");
  cmd->callback([] {
    run_guarded([] {
      const auto names = problems::freeflyer::configuration_names();
      if (std::find(names.begin(), names.end(), configuration) != names.end()) {
        const auto assembly = problems::freeflyer::configuration_by_name(configuration);
        std::cout << (json ? model_json(configuration, assembly).dump(2) + "\n" : model_text(configuration, assembly));
        return 0;
      }
      std::string path;
      try {
        path = problems::resolve_scenario(configuration);
      } catch (const core::ValidationError& e) {
        throw core::ValidationError("configuration", "unknown configuration '" + configuration +
                                                         "' (expected single, payload, formation or a scenario; " +
                                                         e.what() + ")");
      }
      const problems::Scenario s = problems::load_scenario(path);
      const nlohmann::json j = scenario_model_json(s);
      std::cout << (json ? j.dump(2) + "\n" : scenario_model_text(j));
      return 0;
    });
  });
}

}  // namespace ocplab::apps
