#include <cstdio>
#include <tuple>
#include <filesystem>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/flight.hpp"
#include "control/montecarlo.hpp"
#include "control/plan_cache.hpp"
#include "control/run_files.hpp"
#include "control/run_output.hpp"
#include "control/shard.hpp"

namespace ocplab::apps {
namespace {

/// --replay K: run K alone, with the files of `ocplab run` plus perturbation.json
/// (what was drawn) and run.json (the campaign's figures of the run).
int replay_run(const problems::Scenario& scenario, const control::PlanProvider& planner,
               const control::MonteCarloOptions& options, int index, const std::string& dir) {
  if (index < 0) throw core::ValidationError("replay", "must be a run index >= 0, got " + std::to_string(index));
  // The options are checked before the directory is touched; the run's draw is made here as
  // well as in the replay (cheap and deterministic) so that perturbation.json is on disk
  // before the run and a replay that crashes still says what it was flying.
  const control::Perturbation drawn = control::draw_perturbation(
      scenario, options.seed, index, control::campaign_deadline(scenario, options), options.fault_probability);
  start_run_directory(dir, scenario);
  for (const char* f : {"perturbation.json", "run.json"}) std::filesystem::remove(dir + "/" + f);
  control::write_file_atomically(dir + "/perturbation.json", control::perturbation_json(drawn).dump(2) + "\n");
  std::printf("montecarlo %s: replay of run %d, seed %llu -> %s\n", scenario.name.c_str(), index, options.seed,
              dir.c_str());
  std::fflush(stdout);
  const control::MonteCarloReplay r = control::replay_monte_carlo_run(scenario, planner, options, index);
  control::write_run_directory(dir, scenario, r.result, nlohmann::json::array());
  control::write_file_atomically(dir + "/run.json", control::monte_carlo_run_json(r.run).dump(2) + "\n");
  std::printf("%s: fault %s, %d steps, fallback steps %d, recovery steps %d, silent NaN %d, p rms %.4f max %.4f m\n",
              r.run.status.c_str(), r.run.fault.empty() ? "none" : r.run.fault.c_str(), r.run.steps,
              r.run.fallback_steps, r.run.recovery_steps, r.run.silent_nan, r.run.p_rms, r.run.p_max);
  if (!r.run.message.empty()) std::printf("message: %s\n", r.run.message.c_str());
  std::printf("wrote %s/summary.json, %s, perturbation.json and run.json\n", dir.c_str(),
              r.result.status.ok() ? "steps.csv" : "steps_partial.csv");
  return r.result.status.ok() && r.run.silent_nan == 0 ? 0 : 1;
}

/// The campaign's line of figures and the files written; exit code 0 without crashes and silent NaN, else 1.
int print_campaign(const nlohmann::json& summary, const std::string& dir) {
  std::printf("status %s; crashes %d; silent NaN %d; fallback steps median %s; recovery steps median %s p99 %s "
              "(not recovered %d)\nwrote %s/montecarlo_summary.json, runs.csv and runs.jsonl\n",
              summary["status_counts"].dump().c_str(), summary["crashes"].get<int>(), summary["silent_nan"].get<int>(),
              summary["fallback_steps"]["median"].dump().c_str(), summary["recovery_steps"]["median"].dump().c_str(),
              summary["recovery_steps"]["p99"].dump().c_str(), summary["recovery_steps"]["not_recovered"].get<int>(),
              dir.c_str());
  return summary["crashes"].get<int>() == 0 && summary["silent_nan"].get<int>() == 0 ? 0 : 1;
}

}  // namespace

control::MonteCarloOptions campaign_options(const problems::Scenario& scenario, const MonteCarloArgs& args) {
  control::check_controller_options(scenario);
  control::MonteCarloOptions options;
  options.runs = args.runs;
  options.seed = args.seed;
  options.jobs = args.jobs;
  options.deadline_s = args.deadline_s;
  options.fault_probability = args.fault_probability;
  std::tie(options.shard, options.shards) = control::parse_shard(args.shard);
  control::check_campaign(scenario, options);
  return options;
}

int run_montecarlo(const MonteCarloArgs& args) {
  return run_guarded([&] {
    const problems::Scenario scenario = problems::load_scenario(problems::resolve_scenario(args.scenario));
    control::MonteCarloOptions options = campaign_options(scenario, args);  // before any directory is made
    control::PlanCacheOptions cache_options;
    cache_options.directory = args.plan_cache;
    const control::PlanProvider planner = [&](const problems::Scenario& s) {
      return control::cached_plan(s, cache_options);
    };
    if (args.replay) {
      const std::string dir = args.out.empty() ? "results/montecarlo_" + scenario.name + "/replay_" +
                                                     std::to_string(options.seed) + "_" + std::to_string(*args.replay)
                                               : args.out;
      return replay_run(scenario, planner, options, *args.replay, dir);
    }
    const std::string dir = args.out.empty() ? "results/montecarlo_" + scenario.name : args.out;
    control::make_directory(dir);
    for (const char* f : {"montecarlo_summary.json", "runs.csv", "runs.jsonl"}) std::filesystem::remove(dir + "/" + f);
    const bool tty = stdout_is_terminal();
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
    if (options.shards == 1) {
      std::printf("montecarlo %s: %d runs, seed %llu, %d jobs -> %s\n", scenario.name.c_str(), options.runs,
                  options.seed, options.jobs, dir.c_str());
    } else {
      std::printf("montecarlo %s: %d runs (shard %d/%d: %zu here), seed %llu, %d jobs -> %s\n", scenario.name.c_str(),
                  options.runs, options.shard, options.shards,
                  control::shard_runs(options.runs, options.shard, options.shards).size(), options.seed, options.jobs,
                  dir.c_str());
    }
    std::fflush(stdout);
    std::vector<control::MonteCarloRun> runs;
    const nlohmann::json summary = control::run_monte_carlo(scenario, planner, options, &runs);
    if (tty) std::printf("\n");
    control::write_monte_carlo_directory(dir, summary, runs);
    return print_campaign(summary, dir);
  });
}

int run_montecarlo_merge(const MonteCarloMergeArgs& args) {
  return run_guarded([&] {
    std::vector<control::MonteCarloRun> runs;
    const nlohmann::json summary = control::merge_monte_carlo(args.dirs, &runs);  // checked before anything is written
    control::write_monte_carlo_directory(args.out, summary, runs);
    std::printf("merged %zu shards (%zu runs of %s, seed %llu) into %s\n", args.dirs.size(), runs.size(),
                summary["scenario"].get<std::string>().c_str(), summary["seed"].get<unsigned long long>(),
                args.out.c_str());
    return print_campaign(summary, args.out);
  });
}

void register_montecarlo_commands(CLI::App& app) {
  add_command(app, "montecarlo",
              "Seeded closed-loop runs under random perturbations and injected faults: writes "
              "DIR/montecarlo_summary.json and DIR/runs.csv",
              run_montecarlo, [](CLI::App& cmd, MonteCarloArgs& args) {
                add_scenario_argument(cmd, args.scenario);
                cmd.add_option("--runs", args.runs, "Number of runs (default 100)");
                cmd.add_option("--seed", args.seed, "Seed of the run generator (default 1)");
                cmd.add_option("--jobs", args.jobs, "Runs in parallel, each in its own process (default 1)");
                cmd.add_option("--deadline", args.deadline_s,
                               "Feedback deadline [s] (default: the scenario's controller.deadline_s, else ts/4)");
                cmd.add_option("--fault-probability", args.fault_probability,
                               "Probability of one injected fault per run (0.5)");
                cmd.add_option("--out", args.out, "Output directory (default: results/montecarlo_<scenario>)");
                add_plan_cache_option(cmd, args.plan_cache);
                cmd.add_option("--replay", args.replay,
                               "Run only run K of the campaign (same seed, deadline and fault probability), in this "
                               "process, and write its whole run directory (default DIR: "
                               "results/montecarlo_<scenario>/replay_<seed>_<K>)");
                cmd.add_option("--shard", args.shard,
                               "K/M: run only the runs i with i % M == K - 1, with the campaign's draws (default 1/1)");
              });
  add_command(app, "montecarlo-merge",
              "Joins the shard directories of one campaign (ocplab montecarlo --shard K/M) into one campaign "
              "directory: every run exactly once, the same seed, scenario and settings",
              run_montecarlo_merge, [](CLI::App& cmd, MonteCarloMergeArgs& args) {
                cmd.add_option("dirs", args.dirs, "Shard directories (each written by ocplab montecarlo --shard K/M)")
                    ->required();
                cmd.add_option("--out", args.out, "Output directory")->required();
              });
}

}  // namespace ocplab::apps
