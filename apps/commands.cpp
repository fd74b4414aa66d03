#include "apps/commands.hpp"

#include <iostream>

#include "apps/command_support.hpp"
#include "apps/model_report.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"

namespace ocplab::apps {
namespace {
int g_exit_code = 0;
}  // namespace

void set_exit_code(int code) { g_exit_code = code; }

int last_exit_code() { return g_exit_code; }

void register_model_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("model", "Derived mass, CoM, inertia and actuation matrices of a configuration");
  static std::string configuration;
  static bool json = false;
  cmd->add_option("configuration", configuration, "single | payload | formation")->required();
  cmd->add_flag("--json", json, "Print JSON instead of text");
  cmd->callback([] {
    run_guarded([] {
      const auto assembly = problems::freeflyer::configuration_by_name(configuration);
      if (json) {
        std::cout << model_json(configuration, assembly).dump(2) << "\n";
      } else {
        std::cout << model_text(configuration, assembly);
      }
      return 0;
    });
  });
}

}  // namespace ocplab::apps
