// `ocplab tune`: NMPC weights tuned in closed loop (control/tune.hpp, docs/tuning.md);
// this file parses, prints and writes the files.
#include <cstdio>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/flight.hpp"
#include "control/run_files.hpp"
#include "control/tune.hpp"

namespace ocplab::apps {

control::TuneProblem tune_problem(const problems::Scenario& base, const TuneArgs& args) {
  control::check_controller_options(base);
  control::TuneOptions options;
  options.params = args.params;
  options.algorithm = args.algorithm;
  options.metric = args.metric;
  options.max_evaluations = args.max_evals;
  options.lower = args.lower;
  options.upper = args.upper;
  return control::make_tune_problem(base, options);
}

void write_tune_directory(const std::string& dir, const control::TuneResult& result) {
  control::write_file_atomically(dir + "/tune.csv", result.csv);
  control::write_file_atomically(dir + "/tune.json", result.summary.dump(2) + "\n");
  control::write_file_atomically(dir + "/tuned.yaml", problems::scenario_yaml(result.tuned));
}

int run_tune(const TuneArgs& args) {
  return run_guarded([&] {
    const problems::Scenario base = problems::load_scenario(problems::resolve_scenario(args.scenario));
    const control::TuneProblem problem = tune_problem(base, args);
    const std::string dir = args.out.empty() ? "results/tune_" + base.name : args.out;
    control::make_directory(dir);
    std::printf("tune %s: %zu weights, %s, metric %s, at most %d closed-loop runs\n", base.name.c_str(),
                args.params.size(), args.algorithm.c_str(), args.metric.c_str(), args.max_evals);
    const control::TuneResult res =
        control::tune_weights(problem, memoized_plans(args.plan_cache), [](const control::TuneEvaluation& e) {
          const control::ExperimentResult& r = *e.result;
          std::printf("  %3d  J %.6g  p_rms %.3g mm  att_rms %.3g  %s\n", e.index, e.metric,
                      1e3 * r.summary.error("p").rms, r.summary.error(control::kAttitudeLabel).rms,
                      std::string(core::to_string(r.status.code)).c_str());
          std::fflush(stdout);
        });
    write_tune_directory(dir, res);
    std::printf("best J %.6g (scenario's weights %.6g, %.1f %% better) after %d runs; wrote %s/tune.json, tune.csv, "
                "tuned.yaml\n",
                res.best, res.baseline, 100.0 * res.summary["improvement"].get<double>(), res.evaluations,
                dir.c_str());
    return 0;
  });
}

void register_tune_command(CLI::App& app) {
  add_command(app, "tune",
              "NMPC weights tuned in closed loop (NLopt BOBYQA or COBYLA): DIR/tune.json, DIR/tune.csv, "
              "DIR/tuned.yaml",
              run_tune, [](CLI::App& cmd, TuneArgs& args) {
                add_scenario_argument(cmd, args.scenario);
                cmd.add_option("--param", args.params,
                               "A weight to tune (a positive scenario number: controller.W_p, ...); repeat")
                    ->required();
                cmd.add_option("--algorithm", args.algorithm,
                               "bobyqa | cobyla (default bobyqa; one parameter uses cobyla)");
                cmd.add_option("--metric", args.metric, "tracking | tracking_effort (default tracking, docs/tuning.md)");
                cmd.add_option("--max-evals", args.max_evals, "Closed-loop runs at most (default 40)");
                cmd.add_option("--lower", args.lower, "Lower bound of every weight (default 1e-2)");
                cmd.add_option("--upper", args.upper, "Upper bound of every weight (default 1e4)");
                cmd.add_option("--out", args.out, "Output directory (default: results/tune_<scenario>)");
                add_plan_cache_option(cmd, args.plan_cache);
              });
}

}  // namespace ocplab::apps
