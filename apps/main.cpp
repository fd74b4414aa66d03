// The ocplab command-line tool.
#include <CLI/CLI.hpp>

#include "apps/commands.hpp"
#include "version_info.hpp"  // OCPLAB_GIT_COMMIT, generated at build time (apps/version_info.cmake)

namespace {

/// "ocplab 0.1.0 (commit 0123456789ab)", without the parenthesis when the commit is unknown.
std::string version_text() {
  const std::string commit = OCPLAB_GIT_COMMIT;
  return std::string("ocplab ") + OCPLAB_VERSION + (commit.empty() ? "" : " (commit " + commit + ")");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"ocplab: optimal control and NMPC of free-flying robots"};
  app.require_subcommand(1);
  app.set_version_flag("--version", version_text());
  ocplab::apps::register_commands(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // A parse error prints its message; a command's non-zero exit code (CLI::RuntimeError) prints nothing.
    return app.exit(e);
  }
  return 0;
}
