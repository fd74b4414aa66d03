#include <cstdio>
#include <filesystem>
#include <map>
#include <unistd.h>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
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
          {"overshoot", get("step_response", "overshoot")},
          {"settling_time_s", get("step_response", "settling_time_s")}};
}

}  // namespace

void register_sweep_commands(CLI::App& app) {
  auto* cmd = app.add_subcommand(
      "sweep", "Closed-loop runs over the cartesian grid of scenario overrides: DIR/point_<i>/ per point, DIR/sweep.csv");
  static std::string scenario_arg, out, shard = "1/1", cache = "results/.plan_cache";
  static std::vector<std::string> sets;
  static int jobs = 1;
  cmd->add_option("scenario", scenario_arg, "Scenario file or shipped name")->required();
  cmd->add_option("--set", sets, "key=v1,v2,... (a scenario path, e.g. controller.N=10,20,40); repeat for more axes")
      ->required();
  cmd->add_option("--jobs", jobs, "Points run in parallel, each in its own process (default 1)");
  cmd->add_option("--out", out, "Output directory (default: results/sweep_<scenario>)");
  cmd->add_option("--shard", shard, "K/M: run only the points i with i % M == K - 1 (default 1/1)");
  cmd->add_option("--plan-cache", cache, "Directory of cached plans (default: results/.plan_cache)");
  cmd->callback([] {
    run_guarded([] {
      const problems::Scenario base = problems::load_scenario(problems::resolve_scenario(scenario_arg));
      const std::vector<control::SweepAxis> axes = control::parse_sets(sets);
      const std::vector<control::Overrides> grid = control::expand_grid(axes);
      const auto [k, m] = control::parse_shard(shard);
      if (jobs < 1) throw core::ValidationError("--jobs", "must be >= 1");
      // Every point is built (and validated) before anything runs.
      std::vector<int> mine;
      std::vector<problems::Scenario> scenarios;
      for (std::size_t i = 0; i < grid.size(); ++i) {
        if (static_cast<int>(i) % m != k - 1) continue;
        mine.push_back(static_cast<int>(i));
        scenarios.push_back(control::apply_overrides(base, grid[i]));
      }
      const std::string dir = out.empty() ? "results/sweep_" + base.name : out;
      control::make_directory(dir);
      std::filesystem::remove(dir + "/sweep.csv");
      std::printf("sweep %s: %zu points (shard %d/%d: %zu here), %d jobs -> %s\n", base.name.c_str(), grid.size(), k, m,
                  mine.size(), jobs, dir.c_str());
      // Plans once per distinct planning problem, in this process, before any fork.
      control::PlanCacheOptions cache_options;
      cache_options.directory = cache;
      std::map<std::string, backends::OcpResult> plans;
      const auto plan_of = [&](const problems::Scenario& s) {
        const std::string key = control::plan_key(s);
        auto it = plans.find(key);
        if (it == plans.end()) it = plans.emplace(key, control::cached_plan(s, cache_options)).first;
        return it->second;
      };
      for (const problems::Scenario& s : scenarios) {
        if (s.simulation.reference == problems::Scenario::Simulation::Reference::plan) (void)plan_of(s);
        if (!s.simulation.then.empty()) (void)plan_of(control::load_next_phase(s));
      }
      std::vector<nlohmann::json> rows(mine.size());
      int done = 0;
      const bool tty = ::isatty(STDOUT_FILENO) != 0;
      const auto work = [&](int j) {
        const int index = mine[static_cast<std::size_t>(j)];
        const problems::Scenario& s = scenarios[static_cast<std::size_t>(j)];
        const std::string point_dir = dir + "/point_" + std::to_string(index);
        control::make_directory(point_dir);
        control::clear_run_directory(point_dir);
        control::write_file_atomically(point_dir + "/run.yaml", problems::scenario_yaml(s));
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
      control::write_file_atomically(dir + "/sweep.json",
                            nlohmann::json{{"scenario", base.name},
                                           {"scenario_file", base.file},
                                           {"keys", keys},
                                           {"axes", axes_json},
                                           {"points", grid.size()},
                                           {"shard", shard},
                                           {"indices", mine}}
                                    .dump(2) +
                                "\n");
      control::write_file_atomically(dir + "/sweep.csv", control::sweep_csv(keys, rows));
      int failed = 0;
      for (const nlohmann::json& r : rows) failed += r["status"] != "success";
      std::printf("%zu points run, %d not successful; wrote %s/sweep.csv and sweep.json\n", rows.size(), failed,
                  dir.c_str());
      return failed == 0 ? 0 : 1;
    });
  });

  auto* merge = app.add_subcommand("sweep-merge", "Joins the shard directories of one sweep into one sweep.csv");
  static std::vector<std::string> dirs;
  static std::string merged_out;
  merge->add_option("dirs", dirs, "Shard directories (each written by ocplab sweep --shard K/M)")->required();
  merge->add_option("--out", merged_out, "Output directory")->required();
  merge->callback([] {
    run_guarded([] {
      nlohmann::json info;
      const std::string csv = control::merge_sweeps(dirs, &info);
      control::make_directory(merged_out);
      control::write_file_atomically(merged_out + "/sweep.csv", csv);
      control::write_file_atomically(merged_out + "/sweep.json", info.dump(2) + "\n");
      std::printf("merged %zu shards (%d points) into %s/sweep.csv\n", dirs.size(), info.value("points", 0),
                  merged_out.c_str());
      return 0;
    });
  });
}

}  // namespace ocplab::apps
