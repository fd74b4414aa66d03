#include <algorithm>
#include <functional>
#include <cstdio>
#include <optional>
#include <set>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/flight.hpp"
#include "control/experiment.hpp"
#include "control/plan_cache.hpp"
#include "control/run_files.hpp"
#include "control/run_output.hpp"
#include "control/sweep.hpp"
#include "backends/qp/qp_json.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {

namespace {
constexpr const char* kDefaultScenario = "obstacle";  // the one-obstacle experiment (Sec. 6.5.1)

/// Which steps' QPs --dump-qp writes: listed rows of steps.csv, or every step off the fast path.
struct QpDumpSelection {
  bool fallback = false;
  std::set<std::size_t> rows;
  [[nodiscard]] bool empty() const { return !fallback && rows.empty(); }
};

QpDumpSelection parse_dump_qp(const std::string& text) {
  QpDumpSelection sel;
  if (text.empty()) return sel;
  if (text == "fallback") {
    sel.fallback = true;
    return sel;
  }
  std::size_t at = 0;
  while (at <= text.size()) {
    const std::size_t comma = std::min(text.find(',', at), text.size());
    const std::string item = text.substr(at, comma - at);
    std::size_t used = 0;
    long long v = -1;
    try {
      v = std::stoll(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (item.empty() || used != item.size() || v < 0) {
      throw core::ValidationError("--dump-qp", "expected rows of steps.csv (0-based, comma-separated) or 'fallback', got '" +
                                                   item + "'");
    }
    sel.rows.insert(static_cast<std::size_t>(v));
    at = comma + 1;
  }
  return sel;
}
}  // namespace

Flight fly(const problems::Scenario& scenario, const RunArgs& args, const std::string& dir,
           const std::function<void(const std::string&)>& say, control::ExperimentOptions options,
           const std::function<void()>& started) {
  control::check_controller_options(scenario);
  const QpDumpSelection dump = parse_dump_qp(args.dump_qp);  // checked before anything is written
  if (!dump.empty() && dir.empty()) throw core::ValidationError("--dump-qp", "needs an output directory");
  control::PlanCacheOptions cache_options;
  cache_options.directory = args.plan_cache;
  cache_options.use_cache = !args.no_cache;
  cache_options.progress = say && stdout_is_terminal();
  const std::string& plan_file = args.plan;
  // A given plan is read (and checked against the model) before anything is written.
  std::optional<backends::OcpResult> given;
  if (!plan_file.empty()) {
    given.emplace();
    // A free-time plan (horizon.free_time) carries its duration T as a last column: read
    // against the planning OCP's model; the experiment tracks the model's states.
    const bool free_time = scenario.free_time.has_value();
    given->trajectory = free_time ? control::read_plan_csv(plan_file, problems::build_planning_ocp(scenario).model())
                                  : control::read_plan_csv(plan_file, *scenario.model.model);
    given->summary.backend = "file";
  }
  Flight flight;
  const control::PlanProvider planner = [&](const problems::Scenario& s) {
    char line[512];
    if (given && s.name == scenario.name) {
      std::snprintf(line, sizeof line, "plan %s: %s (%ld knots)", s.name.c_str(), plan_file.c_str(),
                    static_cast<long>(given->trajectory.x.cols()));
      if (say) say(line);
      flight.plans.push_back({{"scenario", s.name}, {"file", plan_file}, {"status", "success"}, {"cached", false}});
      return *given;
    }
    bool hit = false;
    const backends::OcpResult r = control::cached_plan(s, cache_options, &hit);
    std::snprintf(line, sizeof line, "plan %s (%s, %d knots): %s%s, cost %.6g, c_max %.2e, %.2f s", s.name.c_str(),
                  s.planner.backend.c_str(), s.knots, hit ? "cached " : "",
                  std::string(core::to_string(r.summary.status.code)).c_str(), r.summary.cost, r.summary.c_max,
                  r.summary.solve_time_s);
    if (say) say(line);
    flight.plans.push_back({{"scenario", s.name},
                            {"key", control::plan_key(s)},
                            {"backend", s.planner.backend},
                            {"status", std::string(core::to_string(r.summary.status.code))},
                            {"cached", hit},
                            {"iterations", r.summary.iterations},
                            {"cost", r.summary.cost},
                            {"c_max", r.summary.c_max},
                            {"solve_time_s", r.summary.solve_time_s}});
    return r;
  };
  if (!dump.empty()) {
    options.after_feedback = [&, previous = options.after_feedback](std::size_t row, int controller,
                                                                    const control::MpcStep& step,
                                                                    const control::MpcController& mpc) {
      if (previous) previous(row, controller, step, mpc);
      if (!mpc.solves_qp() || !(dump.rows.count(row) || (dump.fallback && !step.fast_path))) return;
      qp::write_qp_json_file(mpc.solver().qp(), dir + "/qp_" + std::to_string(row) + ".json");
      ++flight.dumped_qps;
    };
  }
  if (!dir.empty()) start_run_directory(dir, scenario);
  if (started) started();
  flight.result = control::run_experiment(scenario, planner, options);
  flight.summary = dir.empty() ? control::summary_json(scenario, flight.result, flight.plans)
                               : control::write_run_directory(dir, scenario, flight.result, flight.plans);
  return flight;
}

int run_run(const RunArgs& args) {
  return run_guarded([&] {
    const std::string name = args.scenario.empty() ? kDefaultScenario : args.scenario;
    problems::Scenario scenario = problems::load_scenario(problems::resolve_scenario(name));
    if (!args.sets.empty()) {
      control::Overrides overrides;
      for (const control::SweepAxis& a : control::parse_sets(args.sets)) {
        if (a.values.size() != 1) throw core::ValidationError("--set " + a.key, "run takes one value per key");
        overrides.emplace_back(a.key, a.values.front());
      }
      scenario = control::apply_overrides(scenario, overrides);
    }
    const std::string dir = args.out.empty() ? "results/run_" + scenario.name : args.out;
    const bool tty = stdout_is_terminal();
    control::ExperimentOptions options;
    if (tty) {
      options.progress = [](double t, double t_end, const control::LoopRecord& last) {
        std::printf("\r  t %7.2f / %.2f s  e_p %.4f m  e_att %.4f  fd %6.1f us  %-10s", t, t_end, last.e_p,
                    last.e_att, 1e6 * last.step.feedback_s, backends::rti::to_string(last.step.source));
        std::fflush(stdout);
      };
    }
    const auto started = [&] {
      std::printf("run %s -> %s\n", scenario.name.c_str(), dir.c_str());
      std::fflush(stdout);
    };
    const auto say = [](const std::string& line) {
      std::printf("%s\n", line.c_str());
      std::fflush(stdout);
    };
    const Flight flight = fly(scenario, args, dir, say, options, started);
    if (tty) std::printf("\n");
    const control::ExperimentResult& result = flight.result;
    const nlohmann::json& summary = flight.summary;
    const bool ok = result.status.ok();
    const control::ExperimentSummary& s = result.summary;
    std::printf("%s: %d steps, %.1f s simulated in %.2f s wall; p rms %.4f max %.4f m; att rms %.4f max %.4f; "
                "feedback delay mean %.1f us max %.1f us; clearance %.3f m; non-optimal steps %d\n",
                std::string(core::to_string(result.status.code)).c_str(), s.steps,
                summary["simulated_s"].is_number() ? summary["simulated_s"].get<double>() : 0.0, result.wall_time_s,
                s.error("p").rms, s.error("p").max, s.error(control::kAttitudeLabel).rms,
                s.error(control::kAttitudeLabel).max, 1e6 * s.delay.mean, 1e6 * s.delay.max,
                s.min_obstacle_clearance_m, s.non_optimal_steps);
    if (!ok) std::printf("message: %s\n", result.status.message.c_str());
    std::printf("wrote %s/summary.json, %s and run.yaml\n", dir.c_str(),
                ok ? "steps.csv, predictions.csv" : "steps_partial.csv");
    if (!args.dump_qp.empty()) {
      std::printf("wrote %d QPs as %s/qp_<row>.json (ocplab qp FILE)\n", flight.dumped_qps, dir.c_str());
    }
    return ok ? 0 : 1;
  });
}

void register_run_command(CLI::App& app) {
  add_command(app, "run",
              "Closed-loop experiment of a scenario: plans (cached), flies the NMPC on the plant, writes "
              "DIR/steps.csv, DIR/summary.json and DIR/run.yaml",
              run_run, [](CLI::App& cmd, RunArgs& args) {
                cmd.add_option("scenario", args.scenario,
                               std::string("Scenario file or shipped name (default: ") + kDefaultScenario + ")");
                cmd.add_option("--out", args.out, "Output directory (default: results/run_<scenario>)");
                add_plan_cache_option(cmd, args.plan_cache);
                cmd.add_flag("--no-cache", args.no_cache, "Solve the plans again (the cache entries are refreshed)");
                cmd.add_option("--plan", args.plan,
                               "Track this plan.csv (e.g. from `ocplab plan`, any backend) instead of planning the "
                               "first phase");
                cmd.add_option("--set", args.sets,
                               "Override a scenario key, key=value (repeatable; as `ocplab sweep --set` with one "
                               "value), e.g. --set simulation.sensor.model=odometry");
                cmd.add_option("--dump-qp", args.dump_qp,
                               "Write the QPs of these steps.csv rows (0-based, comma-separated) or of every step off "
                               "the fast path ('fallback') as DIR/qp_<row>.json, for `ocplab qp`");
              });
}

}  // namespace ocplab::apps
