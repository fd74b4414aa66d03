#include "apps/commands.hpp"

namespace ocplab::apps {

void register_verify_plant_command(CLI::App& app) {
  app.add_subcommand("verify-plant", "Plant vs prediction-model accelerations (thesis Sec. 6.1)");
}

}  // namespace ocplab::apps
