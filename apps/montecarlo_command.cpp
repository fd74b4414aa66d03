#include <cstdio>
#include <filesystem>
#include <unistd.h>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "apps/montecarlo.hpp"
#include "apps/plan_cache.hpp"
#include "apps/run_files.hpp"

namespace ocplab::apps {

void register_montecarlo_command(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "montecarlo", "Seeded closed-loop runs under random perturbations and injected faults: writes "
                    "DIR/montecarlo_summary.json and DIR/runs.csv");
  static std::string scenario_arg;
  static std::string out;
  static std::string cache = "results/.plan_cache";
  static MonteCarloOptions options;
  cmd->add_option("scenario", scenario_arg, "Scenario file or shipped name")->required();
  cmd->add_option("--runs", options.runs, "Number of runs (default 100)");
  cmd->add_option("--seed", options.seed, "Seed of the run generator (default 1)");
  cmd->add_option("--jobs", options.jobs, "Runs in parallel, each in its own process (default 1)");
  cmd->add_option("--deadline", options.deadline_s,
                  "Feedback deadline [s] (default: the scenario's controller.deadline_s, else ts/4)");
  cmd->add_option("--fault-probability", options.fault_probability, "Probability of one injected fault per run (0.5)");
  cmd->add_option("--out", out, "Output directory (default: results/montecarlo_<scenario>)");
  cmd->add_option("--plan-cache", cache, "Directory of cached plans (default: results/.plan_cache)");
  cmd->callback([] {
    run_guarded([] {
      const problems::Scenario scenario = problems::load_scenario(problems::resolve_scenario(scenario_arg));
      const std::string dir = out.empty() ? "results/montecarlo_" + scenario.name : out;
      make_directory(dir);
      for (const char* f : {"montecarlo_summary.json", "runs.csv"}) std::filesystem::remove(dir + "/" + f);
      PlanCacheOptions cache_options;
      cache_options.directory = cache;
      const sim::PlanProvider planner = [&](const problems::Scenario& s) {
        return cached_plan(s, cache_options);
      };
      const bool tty = ::isatty(STDOUT_FILENO) != 0;
      options.progress = [tty](int done, int total) {
        if (tty) {
          std::printf("\r  %d / %d runs", done, total);
        } else if (done == total || (total >= 10 && done % (total / 10) == 0)) {
          // A log (a long campaign's output in a file): a line every tenth.
          std::printf("  %d / %d runs\n", done, total);
        } else {
          return;
        }
        std::fflush(stdout);
      };
      std::printf("montecarlo %s: %d runs, seed %llu, %d jobs -> %s\n", scenario.name.c_str(), options.runs,
                  options.seed, options.jobs, dir.c_str());
      std::fflush(stdout);
      std::vector<MonteCarloRun> runs;
      const nlohmann::json summary = run_monte_carlo(scenario, planner, options, &runs);
      if (tty) std::printf("\n");
      write_file_atomically(dir + "/runs.csv", monte_carlo_csv(runs));
      write_file_atomically(dir + "/montecarlo_summary.json", summary.dump(2) + "\n");
      std::printf("status %s; crashes %d; silent NaN %d; fallback steps median %s; recovery steps median %s p99 %s "
                  "(not recovered %d)\nwrote %s/montecarlo_summary.json and runs.csv\n",
                  summary["status_counts"].dump().c_str(), summary["crashes"].get<int>(),
                  summary["silent_nan"].get<int>(), summary["fallback_steps"]["median"].dump().c_str(),
                  summary["recovery_steps"]["median"].dump().c_str(), summary["recovery_steps"]["p99"].dump().c_str(),
                  summary["recovery_steps"]["not_recovered"].get<int>(), dir.c_str());
      return summary["crashes"].get<int>() == 0 && summary["silent_nan"].get<int>() == 0 ? 0 : 1;
    });
  });
}

}  // namespace ocplab::apps
