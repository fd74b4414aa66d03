#pragma once
// Subcommand registration.  Each register_* adds a CLI11 subcommand whose
// callback runs the command and stores its exit code.
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace ocplab::apps {

void register_model_command(CLI::App& app);
void register_verify_plant_command(CLI::App& app);
void register_plan_command(CLI::App& app);
void register_qp_command(CLI::App& app);
void register_run_command(CLI::App& app);
void register_montecarlo_command(CLI::App& app);
void register_report_command(CLI::App& app);
void register_sweep_commands(CLI::App& app);
void register_tune_command(CLI::App& app);
/// A Python 3 with matplotlib and numpy for the report ("" if none; tried lists the candidates).
std::string find_report_python(std::vector<std::string>* tried = nullptr);
/// Exit code of the subcommand that ran (0 success, 1 runtime failure, 2 bad input).
int last_exit_code();

}  // namespace ocplab::apps
