// The ocplab command-line tool.
#include <CLI/CLI.hpp>

#include "apps/commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"ocplab: optimal control and NMPC of free-flying robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("ocplab ") + OCPLAB_VERSION);
  ocplab::apps::register_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // A parse error prints its message; a command's non-zero exit code (CLI::RuntimeError) prints nothing.
    return app.exit(e);
  }
  return 0;
}
