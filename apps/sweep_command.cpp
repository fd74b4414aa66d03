#include <cstdio>
#include <filesystem>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/flight.hpp"
#include "control/plan_cache.hpp"
#include "control/process_pool.hpp"
#include "control/run_files.hpp"
#include "control/run_output.hpp"
#include "control/sweep.hpp"
#include "control/experiment.hpp"

namespace ocplab::apps {
namespace {

nlohmann::json figures_of(const nlohmann::json& summary) {
  const auto get = [&](const char* group, const char* key) {
    return summary.contains(group) && summary[group].is_object() && summary[group].contains(key) ? summary[group][key]
                                                                                               : nlohmann::json(nullptr);
  };
  return {{"status", summary["status"]},
          {"steps", summary["steps"]},
          {"wall_time_s", summary["wall_time_s"]},
          {"p_rms", get("tracking", "p_rms")},
          {"p_max", get("tracking", "p_max")},
          {"v_rms", get("tracking", "v_rms")},
          {"att_rms", get("tracking", "att_rms")},
          {"att_max", get("tracking", "att_max")},
          {"w_rms", get("tracking", "w_rms")},
          {"fd_mean_s", get("feedback_delay_s", "mean")},
          {"fd_p50_s", get("feedback_delay_s", "p50")},
          {"fd_p99_s", get("feedback_delay_s", "p99")},
          {"fd_max_s", get("feedback_delay_s", "max")},
          {"feedback_mean_s", get("feedback_time_s", "mean")},
          {"preparation_mean_s", get("preparation_s", "mean")},
          {"min_obstacle_clearance_m", summary["min_obstacle_clearance_m"]},
          {"energy", summary["energy"]},
          {"non_optimal_steps", summary["non_optimal_steps"]},
          {"off_fast_path_steps", summary["off_fast_path_steps"]},
          {"overshoot", get("step_response", "overshoot")},
          {"settling_time_s", get("step_response", "settling_time_s")},
          {"shaft_energy_J", summary.contains("shaft_energy_J") ? summary["shaft_energy_J"] : nlohmann::json(nullptr)}};
}

}  // namespace

SweepOutcome sweep(const problems::Scenario& base, const SweepArgs& args, bool quiet) {
  const std::vector<control::SweepAxis> axes = control::parse_sets(args.sets);
  const std::vector<control::Overrides> grid = control::expand_grid(axes);
  const auto [k, m] = control::parse_shard(args.shard);
  const int jobs = args.jobs;
  if (jobs < 1) throw core::ValidationError("--jobs", "must be >= 1");
  // Every point is built (and validated) before anything runs.
  std::vector<int> mine;
  std::vector<problems::Scenario> scenarios;
  for (std::size_t i = 0; i < grid.size(); ++i) {
    if (!control::in_shard(static_cast<int>(i), k, m)) continue;
    mine.push_back(static_cast<int>(i));
    scenarios.push_back(control::apply_overrides(base, grid[i]));
    control::check_controller_options(scenarios.back());
  }
  const std::string dir = args.out.empty() ? "results/sweep_" + base.name : args.out;
  control::make_directory(dir);
  std::filesystem::remove(dir + "/sweep.csv");
  if (!quiet) {
    std::printf("sweep %s: %zu points (shard %d/%d: %zu here), %d jobs -> %s\n", base.name.c_str(), grid.size(), k,
                m, mine.size(), jobs, dir.c_str());
  }
  // Plans once per distinct planning problem, in this process, before any fork.
  const control::PlanProvider plan_of = memoized_plans(args.plan_cache);
  for (const problems::Scenario& s : scenarios) {
    if (s.simulation.reference == problems::Scenario::Simulation::Reference::plan) (void)plan_of(s);
    if (!s.simulation.then.empty()) (void)plan_of(control::load_next_phase(s));
  }
  std::vector<nlohmann::json> rows(mine.size());
  int done = 0;
  const bool tty = !quiet && stdout_is_terminal();
  const auto work = [&](int j) {
    const int index = mine[static_cast<std::size_t>(j)];
    const problems::Scenario& s = scenarios[static_cast<std::size_t>(j)];
    const std::string point_dir = dir + "/point_" + std::to_string(index);
    start_run_directory(point_dir, s);
    const control::ExperimentResult r = control::run_experiment(s, plan_of);
    nlohmann::json row = figures_of(control::write_run_directory(point_dir, s, r, nlohmann::json::array()));
    row["dir"] = point_dir;
    return row.dump() + "\n";
  };
  control::run_forked(static_cast<int>(mine.size()), jobs, work, [&](const control::ChildResult& c) {
    const int index = mine[static_cast<std::size_t>(c.index)];
    nlohmann::json row;
    if (!c.crashed) {
      try {
        row = nlohmann::json::parse(c.output);
      } catch (const std::exception&) {
        row = nlohmann::json::object();
      }
    }
    if (c.crashed || !row.contains("status")) row = {{"status", "crash"}, {"dir", c.message}};
    row["index"] = index;
    nlohmann::json ov = nlohmann::json::object();
    for (const auto& [key, value] : grid[static_cast<std::size_t>(index)]) ov[key] = value;
    row["overrides"] = ov;
    rows[static_cast<std::size_t>(c.index)] = row;
    ++done;
    if (tty) {
      std::printf("\r  %d / %zu points", done, mine.size());
      std::fflush(stdout);
    }
  });
  if (tty) std::printf("\n");
  std::vector<std::string> keys;
  nlohmann::json axes_json = nlohmann::json::array();
  for (const control::SweepAxis& a : axes) {
    keys.push_back(a.key);
    axes_json.push_back({{"key", a.key}, {"values", a.values}});
  }
  SweepOutcome outcome;
  outcome.dir = dir;
  outcome.info = {{"scenario", base.name}, {"scenario_file", base.file}, {"keys", keys},         {"axes", axes_json},
                  {"points", grid.size()}, {"shard", args.shard},        {"indices", mine}};
  control::write_file_atomically(dir + "/sweep.json", outcome.info.dump(2) + "\n");
  control::write_file_atomically(dir + "/sweep.csv", control::sweep_csv(keys, rows));
  for (const nlohmann::json& r : rows) outcome.failed += r["status"] != "success";
  if (!quiet) {
    std::printf("%zu points run, %d not successful; wrote %s/sweep.csv and sweep.json\n", rows.size(),
                outcome.failed, dir.c_str());
  }
  outcome.rows = std::move(rows);
  return outcome;
}

int run_sweep(const SweepArgs& args) {
  return run_guarded([&] {
    const problems::Scenario base = problems::load_scenario(problems::resolve_scenario(args.scenario));
    return sweep(base, args, false).failed == 0 ? 0 : 1;
  });
}

int run_sweep_merge(const SweepMergeArgs& args) {
  return run_guarded([&] {
    nlohmann::json info;
    const std::string csv = control::merge_sweeps(args.dirs, &info);
    control::make_directory(args.out);
    control::write_file_atomically(args.out + "/sweep.csv", csv);
    control::write_file_atomically(args.out + "/sweep.json", info.dump(2) + "\n");
    std::printf("merged %zu shards (%d points) into %s/sweep.csv\n", args.dirs.size(), info.value("points", 0),
                args.out.c_str());
    return 0;
  });
}

void register_sweep_commands(CLI::App& app) {
  add_command(app, "sweep",
              "Closed-loop runs over the cartesian grid of scenario overrides: DIR/point_<i>/ per point, DIR/sweep.csv",
              run_sweep, [](CLI::App& cmd, SweepArgs& args) {
                add_scenario_argument(cmd, args.scenario);
                cmd.add_option("--set", args.sets,
                               "key=v1,v2,... (a scenario path, e.g. controller.N=10,20,40); repeat for more axes")
                    ->required();
                cmd.add_option("--jobs", args.jobs, "Points run in parallel, each in its own process (default 1)");
                cmd.add_option("--out", args.out, "Output directory (default: results/sweep_<scenario>)");
                cmd.add_option("--shard", args.shard, "K/M: run only the points i with i % M == K - 1 (default 1/1)");
                add_plan_cache_option(cmd, args.plan_cache);
              });
  add_command(app, "sweep-merge", "Joins the shard directories of one sweep into one sweep.csv", run_sweep_merge,
              [](CLI::App& cmd, SweepMergeArgs& args) {
                cmd.add_option("dirs", args.dirs, "Shard directories (each written by ocplab sweep --shard K/M)")
                    ->required();
                cmd.add_option("--out", args.out, "Output directory")->required();
              });
}

}  // namespace ocplab::apps
