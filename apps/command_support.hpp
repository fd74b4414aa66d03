#pragma once
// Shared plumbing of the subcommands: error reporting and exit codes, the CLI11
// subcommand that fills an Args and runs the command, options several commands
// share, and the plans of a process.
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <unistd.h>
#include <utility>

#include "control/experiment.hpp"
#include "control/plan_cache.hpp"
#include "control/run_files.hpp"
#include "control/run_output.hpp"
#include "problems/scenario.hpp"
#include "core/validation.hpp"

namespace ocplab::apps {

/// Runs a command body and returns its exit code; a ValidationError (bad input, the
/// message names the field) returns 2, any other exception 1, both after one
/// "ocplab: error:" line on stderr.
template <class Body>
int run_guarded(Body&& body) {
  try {
    return body();
  } catch (const core::ValidationError& e) {
    std::cerr << "ocplab: error: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "ocplab: error: " << e.what() << "\n";
    return 1;
  }
}

/// Adds subcommand `name`: `bind(cmd, args)` ties its options to the fields of an Args
/// the subcommand owns, and its callback calls `run(args)`.  A non-zero code leaves
/// CLI::App::parse as a CLI::RuntimeError, which CLI::App::exit turns into that exit
/// code without printing anything.
template <class Args, class Bind>
CLI::App* add_command(CLI::App& app, const std::string& name, const std::string& description,
                      int (*run)(const Args&), Bind&& bind) {
  CLI::App* cmd = app.add_subcommand(name, description);
  auto args = std::make_shared<Args>();
  std::forward<Bind>(bind)(*cmd, *args);
  cmd->callback([run, args] {
    if (const int code = run(*args); code != 0) throw CLI::RuntimeError(code);
  });
  return cmd;
}

/// The positional scenario of the closed-loop commands (required).
inline void add_scenario_argument(CLI::App& cmd, std::string& scenario) {
  cmd.add_option("scenario", scenario, "Scenario file or shipped name")->required();
}

/// --plan-cache DIR.
inline void add_plan_cache_option(CLI::App& cmd, std::string& directory) {
  cmd.add_option("--plan-cache", directory, "Directory of cached plans (default: results/.plan_cache)");
}

/// Progress lines only on a terminal (quiet when the output is a file or a pipe).
inline bool stdout_is_terminal() { return ::isatty(STDOUT_FILENO) != 0; }

/// A run directory for `scenario`: made, emptied of the result files of an earlier
/// run (none survives into this one), and given the resolved scenario as run.yaml.
inline void start_run_directory(const std::string& dir, const problems::Scenario& scenario) {
  control::make_directory(dir);
  control::clear_run_directory(dir);
  control::write_file_atomically(dir + "/run.yaml", problems::scenario_yaml(scenario));
}

/// Plans through the cache in `directory`, each distinct planning problem (plan_key)
/// solved or read once: the map is shared by the provider's copies, and a forked child
/// finds the plans its parent made before the fork.
inline control::PlanProvider memoized_plans(const std::string& directory) {
  control::PlanCacheOptions options;
  options.directory = directory;
  auto plans = std::make_shared<std::map<std::string, backends::OcpResult>>();
  return [options, plans](const problems::Scenario& s) {
    const std::string key = control::plan_key(s);
    auto it = plans->find(key);
    if (it == plans->end()) it = plans->emplace(key, control::cached_plan(s, options)).first;
    return it->second;
  };
}

}  // namespace ocplab::apps
