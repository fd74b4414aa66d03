#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <optional>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "backends/solver.hpp"
#include "control/compare.hpp"
#include "control/plan_output.hpp"
#include "control/run_files.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {

int run_plan(const PlanArgs& args) {
  return run_guarded([&] {
    const problems::Scenario scenario = problems::load_scenario(problems::resolve_scenario(args.scenario));
    const core::Ocp ocp = problems::build_planning_ocp(scenario);
    const std::string id = args.backend.empty() ? scenario.planner.backend : args.backend;
    backends::SolverConfig config = control::planner_config(scenario, id, args.transcription);
    // A progress line on a terminal; quiet when the output is a file or a pipe.
    const bool tty = stdout_is_terminal();
    if (tty) {
      config.progress = [](const backends::IterationRecord& r) {
        std::printf("\r  iteration %4d  objective %.6e  primal inf %.2e  dual inf %.2e  %7.1f s", r.iteration,
                    r.objective, r.primal_infeasibility, r.dual_infeasibility, r.time_s);
        std::fflush(stdout);
      };
    }
    // Ipopt takes the warm point's multipliers only with its warm_start option, which a
    // warm start turns on unless the scenario sets it.
    const auto has = [&](const char* key) {
      return std::any_of(config.options.begin(), config.options.end(), [&](const auto& kv) { return kv.first == key; });
    };
    if (!args.warm_start.empty() && id == "ipopt" && !has("warm_start")) config.options.emplace_back("warm_start", "true");
    auto solver = backends::make_solver(id, config);
    core::Trajectory guess = problems::initial_guess(scenario, ocp);
    if (!args.guess.empty() && !args.warm_start.empty()) {
      throw core::ValidationError("--warm-start", "give --guess or --warm-start, not both (a warm start is its plan's guess)");
    }
    if (!args.guess.empty()) guess = control::read_guess_csv(args.guess, ocp, guess);
    std::optional<backends::OcpResult> warm;
    if (!args.warm_start.empty()) {
      warm = control::read_warm_start(args.warm_start, ocp, guess, id);
      guess = warm->trajectory;
    }
    const std::string dir = args.out.empty() ? "results/plan_" + scenario.name : args.out;
    control::make_directory(dir);  // before the solve: a directory that cannot be made fails at once
    std::printf("planning %s (%d knots, nx %d, nu %d) with %s / %s ...\n", scenario.name.c_str(), ocp.horizon() + 1,
                ocp.nx(), ocp.nu(), id.c_str(),
                config.transcription.empty() ? "its default transcription" : config.transcription.c_str());
    std::fflush(stdout);
    const backends::OcpResult result = solver->solve(ocp, guess, warm ? &*warm : nullptr);
    if (tty) std::printf("\n");
    const bool usable = control::write_plan_directory(dir, scenario, ocp, result);
    std::printf("%s\nwrote %s/plan.json%s\n", result.summary.brief_report().c_str(), dir.c_str(),
                usable ? " and plan.csv" : " (no plan.csv: the solve did not succeed)");
    return result.summary.status.ok() ? 0 : 1;
  });
}

void register_plan_command(CLI::App& app) {
  add_command(app, "plan", "Offline trajectory of a scenario: writes DIR/plan.csv and DIR/plan.json", run_plan,
              [](CLI::App& cmd, PlanArgs& args) {
                cmd.add_option("scenario", args.scenario, "Scenario file, or the name of a shipped one (e.g. step)")
                    ->required();
                cmd.add_option("--backend", args.backend, "Solver backend (default: the scenario's planner.backend)");
                cmd.add_option("--transcription", args.transcription,
                               "ms | multiple_shooting | collocation | single_shooting (default: the scenario's "
                               "planner.transcription, or the backend's own default when --backend differs from the "
                               "scenario's)");
                cmd.add_option("--guess", args.guess,
                               "A plan.csv as the initial guess (default: the scenario's straight line)");
                cmd.add_option("--warm-start", args.warm_start,
                               "A directory written by `ocplab plan` for the same problem and backend: starts from its "
                               "plan.csv and its warm_start.json (multipliers; ALTRO's penalty)");
                cmd.add_option("--out", args.out, "Output directory (default: results/plan_<scenario>)");
              });
}

}  // namespace ocplab::apps
