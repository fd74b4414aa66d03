#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/plan_output.hpp"
#include "control/run_files.hpp"
#include "backends/solver.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {

void register_plan_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("plan", "Offline trajectory of a scenario: writes DIR/plan.csv and DIR/plan.json");
  static std::string scenario_arg;
  static std::string backend;
  static std::string transcription;
  static std::string out;
  cmd->add_option("scenario", scenario_arg, "Scenario file, or the name of a shipped one (e.g. step)")->required();
  cmd->add_option("--backend", backend, "Solver backend (default: the scenario's planner.backend)");
  cmd->add_option("--transcription", transcription,
                  "ms | multiple_shooting | collocation | single_shooting (default: the scenario's planner.transcription, "
                  "or the backend's own default when --backend differs from the scenario's)");
  cmd->add_option("--out", out, "Output directory (default: results/plan_<scenario>)");
  cmd->callback([] {
    run_guarded([] {
      const problems::Scenario scenario = problems::load_scenario(problems::resolve_scenario(scenario_arg));
      const core::Ocp ocp = problems::build_planning_ocp(scenario);
      const std::string id = backend.empty() ? scenario.planner.backend : backend;
      // The scenario's transcription and options belong to its backend: another
      // --backend gets its own defaults (nlopt-slsqp: single shooting).
      const bool scenario_backend = id == scenario.planner.backend;
      backends::SolverConfig config;
      config.transcription = !transcription.empty() ? transcription
                             : scenario_backend     ? scenario.planner.transcription
                                                    : std::string();
      if (scenario_backend) config.options = scenario.planner.options;
      // A progress line on a terminal; quiet when the output is a file or a pipe.
      const bool tty = ::isatty(STDOUT_FILENO) != 0;
      if (tty) {
        config.progress = [](const backends::IterationRecord& r) {
          std::printf("\r  iteration %4d  objective %.6e  primal inf %.2e  dual inf %.2e  %7.1f s", r.iteration,
                      r.objective, r.primal_infeasibility, r.dual_infeasibility, r.time_s);
          std::fflush(stdout);
        };
      }
      auto solver = backends::make_solver(id, config);
      const std::string dir = out.empty() ? "results/plan_" + scenario.name : out;
      control::make_directory(dir);
      std::printf("planning %s (%d knots, nx %d, nu %d) with %s / %s ...\n", scenario.name.c_str(),
                  ocp.horizon() + 1, ocp.nx(), ocp.nu(), id.c_str(),
                  config.transcription.empty() ? "its default transcription" : config.transcription.c_str());
      std::fflush(stdout);
      const backends::OcpResult result = solver->solve(ocp, problems::initial_guess(scenario, ocp));
      if (tty) std::printf("\n");
      // plan.csv only for a usable plan (a stale one from an earlier run is removed, so no
      // trajectory file outlives a failed solve); plan.json always, it carries the status.
      const std::string csv_path = dir + "/plan.csv";
      const bool usable = result.summary.status.ok() && result.trajectory.x.cols() == ocp.horizon() + 1;
      if (usable) {
        control::write_file_atomically(csv_path, control::plan_csv(ocp.model(), result.trajectory));
      } else {
        std::filesystem::remove(csv_path);
      }
      control::write_file_atomically(dir + "/plan.json", control::plan_json(scenario, ocp, result).dump(2) + "\n");
      std::printf("%s\nwrote %s/plan.json%s\n", result.summary.brief_report().c_str(), dir.c_str(),
                  usable ? " and plan.csv" : " (no plan.csv: the solve did not succeed)");
      return result.summary.status.ok() ? 0 : 1;
    });
  });
}

}  // namespace ocplab::apps
