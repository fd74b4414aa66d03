#include "apps/commands.hpp"

#include <exception>
#include <iostream>

#include "apps/model_report.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"

namespace ocplab::apps {
namespace {

int g_exit_code = 0;

/// Runs a command body, turning exceptions into an error line and exit code.
template <class Body>
void run_guarded(Body&& body) {
  try {
    g_exit_code = body();
  } catch (const core::ValidationError& e) {
    std::cerr << "ocplab: error: " << e.what() << "\n";
    g_exit_code = 2;
  } catch (const std::exception& e) {
    std::cerr << "ocplab: error: " << e.what() << "\n";
    g_exit_code = 1;
  }
}

}  // namespace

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
