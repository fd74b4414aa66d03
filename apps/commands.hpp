#pragma once
// The subcommands of `ocplab`.  Each is a plain struct of its options, with the
// CLI's defaults, and a function run_<command>(args) that does the command's work
// and returns its exit code: 0 success, 1 runtime failure, 2 bad input (one
// "ocplab: error: <field>: ..." line on stderr).  register_<command>_command adds
// the CLI11 subcommand that only fills the struct and calls the function, so the
// binary exits with the code the function returns; tests call the functions in process.
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "control/experiment.hpp"
#include "control/montecarlo.hpp"
#include "control/plan_cache.hpp"
#include "control/tune.hpp"

namespace CLI {
class App;
}  // namespace CLI

namespace ocplab::apps {

/// `ocplab model CONFIGURATION [--json]`.
struct ModelArgs {
  std::string configuration;  // single | payload | formation, or a scenario (file or shipped name); required
  bool json = false;
};
int run_model(const ModelArgs& args);

/// `ocplab verify-plant [--config C] [--drag] [--csv FILE]`.
struct VerifyPlantArgs {
  std::string configuration = "single";
  bool drag = false;
  std::string csv;  // "": no CSV file
};
int run_verify_plant(const VerifyPlantArgs& args);

/// `ocplab attitude-errors [--out DIR] [--step DEG]`: DIR/attitude_errors.csv, every
/// attitude residual (dtheta, psi, e_R, log), its norm, cost r^T r and d cost / d angle
/// over a 0..360 degree sweep, beside Psi and e_R by their matrix forms (eqs. A.13, A.14).
struct AttitudeErrorsArgs {
  std::string out = "results/attitude_errors";
  double step_deg = 1.0;
};
int run_attitude_errors(const AttitudeErrorsArgs& args);

/// `ocplab plan SCENARIO [--backend ID] [--transcription T] [--guess plan.csv] [--out DIR]`.
struct PlanArgs {
  std::string scenario;       // required
  std::string backend;        // "": the scenario's planner.backend
  std::string transcription;  // "": the scenario's (or the other backend's default)
  std::string guess;          // "": the scenario's initial guess
  std::string warm_start;     // "": none; else a plan directory of the same problem and backend
  std::string out;            // "": results/plan_<scenario>
};
int run_plan(const PlanArgs& args);

/// `ocplab qp FILE [--solver S] [--json] [--out FILE]`.
struct QpArgs {
  std::string file;  // required
  std::string solver = "structured";
  bool json = false;
  std::string out;  // "": no solution file
};
int run_qp(const QpArgs& args);

/// `ocplab run [SCENARIO] [--out DIR] [--plan-cache DIR] [--no-cache] [--plan FILE]`.
struct RunArgs {
  std::string scenario;  // "": the one-obstacle experiment
  std::string out;       // "": results/run_<scenario>
  std::string plan_cache = control::PlanCacheOptions{}.directory;
  bool no_cache = false;
  std::string plan;  // "": plan the first phase
  /// --dump-qp: "" (none), rows of steps.csv ("0,17,250"), or "fallback" (every step
  /// whose feedback left the fast path): their QPs as DIR/qp_<row>.json for `ocplab qp`.
  std::string dump_qp;
  /// --set key=value: scenario overrides (control::apply_overrides), e.g. simulation.sensor.model=odometry.
  std::vector<std::string> sets;
};
int run_run(const RunArgs& args);

/// The work of `ocplab run` on a loaded scenario (the Python module's ocplab.run): checks
/// the controller, plans (cached, or args.plan for the first phase), flies and, when dir
/// is not "", writes the run directory.  `say` gets one line per plan (may be empty);
/// `options` are the closed loop's (progress); args.dump_qp's QPs go to dir.  Bad input throws
/// core::ValidationError before anything is written.
struct Flight {
  control::ExperimentResult result;
  nlohmann::json summary;  // summary.json
  nlohmann::json plans = nlohmann::json::array();
  int dumped_qps = 0;  // QPs written for args.dump_qp
};
/// `started` (may be empty) is called once the input is checked, before the first plan.
Flight fly(const problems::Scenario& scenario, const RunArgs& args, const std::string& dir,
           const std::function<void(const std::string&)>& say, control::ExperimentOptions options,
           const std::function<void()>& started = {});

/// `ocplab montecarlo SCENARIO [--runs N] [--seed S] ... [--shard K/M] [--replay K]`.
struct MonteCarloArgs {
  std::string scenario;  // required
  int runs = control::MonteCarloOptions{}.runs;
  unsigned long long seed = control::MonteCarloOptions{}.seed;
  int jobs = control::MonteCarloOptions{}.jobs;
  double deadline_s = control::MonteCarloOptions{}.deadline_s;  // 0: the scenario's, else ts / 4
  double fault_probability = control::MonteCarloOptions{}.fault_probability;
  std::string out;  // "": results/montecarlo_<scenario> (a replay: .../replay_<seed>_<K>)
  std::string plan_cache = control::PlanCacheOptions{}.directory;
  std::optional<int> replay;  // run only this run of the campaign
  std::string shard = "1/1";  // K/M: only the runs i with i % M == K - 1
};
int run_montecarlo(const MonteCarloArgs& args);
/// The campaign of `args` on a loaded scenario (args.scenario unused), controller and
/// campaign checked (ValidationError naming the field); progress and child_hook empty.
control::MonteCarloOptions campaign_options(const problems::Scenario& scenario, const MonteCarloArgs& args);

/// `ocplab montecarlo-merge DIR... --out DIR`.
struct MonteCarloMergeArgs {
  std::vector<std::string> dirs;  // required
  std::string out;                // required
};
int run_montecarlo_merge(const MonteCarloMergeArgs& args);

/// `ocplab report DIR`.
struct ReportArgs {
  std::string dir;  // required
};
int run_report(const ReportArgs& args);

/// `ocplab sweep SCENARIO --set KEY=V1,V2,... [--set ...] [--jobs N] [--out DIR] [--shard K/M] [--plan-cache DIR]`.
struct SweepArgs {
  std::string scenario;           // required
  std::vector<std::string> sets;  // required: one axis each
  int jobs = 1;
  std::string out;  // "": results/sweep_<scenario>
  std::string shard = "1/1";
  std::string plan_cache = control::PlanCacheOptions{}.directory;
};
int run_sweep(const SweepArgs& args);
/// The work of `ocplab sweep` on a loaded base scenario (args.scenario unused): every
/// point validated before anything runs (ValidationError), then run and written.
struct SweepOutcome {
  std::string dir;
  nlohmann::json info;                // sweep.json
  std::vector<nlohmann::json> rows;   // sweep.csv's rows: index, overrides, figures, dir
  int failed = 0;                     // points not successful
};
SweepOutcome sweep(const problems::Scenario& base, const SweepArgs& args, bool quiet);

/// `ocplab sweep-merge DIR... --out DIR`.
struct SweepMergeArgs {
  std::vector<std::string> dirs;  // required
  std::string out;                // required
};
int run_sweep_merge(const SweepMergeArgs& args);

/// `ocplab compare SCENARIO... [--backends IDS] [--transcriptions TS] [--repeat R] [--jobs J]
/// [--option ID.KEY=VALUE ...] [--guess plan.csv] [--shard K/M] [--out DIR]`.
struct CompareArgs {
  std::vector<std::string> scenarios;  // required
  std::string backends = "ipopt,altro,nlopt-slsqp,rti";
  std::string transcriptions;  // "": each NLP backend's default
  int repeat = 1;
  int jobs = 1;
  std::vector<std::string> options;
  std::string guess;
  std::string shard = "1/1";
  std::string out;  // "": results/compare
};
int run_compare(const CompareArgs& args);
/// The work of `ocplab compare` (the Python module's ocplab.compare): everything checked
/// before anything runs (ValidationError), then the cases and DIR/compare.csv, compare.json.
struct CompareOutcome {
  std::string dir;
  int crashes = 0;
};
CompareOutcome compare(const CompareArgs& args, bool quiet);

/// `ocplab compare-merge DIR... --out DIR`.
struct CompareMergeArgs {
  std::vector<std::string> dirs;  // required
  std::string out;                // required
};
int run_compare_merge(const CompareMergeArgs& args);

/// `ocplab tune SCENARIO --param KEY [--param ...] [--algorithm A] [--metric M] ...`.
struct TuneArgs {
  std::string scenario;             // required
  std::vector<std::string> params;  // required
  std::string algorithm = control::TuneOptions{}.algorithm;
  std::string metric = control::TuneOptions{}.metric;
  int max_evals = control::TuneOptions{}.max_evaluations;
  double lower = control::TuneOptions{}.lower;
  double upper = control::TuneOptions{}.upper;
  std::string out;  // "": results/tune_<scenario>
  std::string plan_cache = control::PlanCacheOptions{}.directory;
};
int run_tune(const TuneArgs& args);
/// The search of `args` on a loaded base scenario (args.scenario unused), checked
/// (ValidationError naming the field); and the files of a finished one (tune.csv,
/// tune.json, tuned.yaml, each atomically).
control::TuneProblem tune_problem(const problems::Scenario& base, const TuneArgs& args);
void write_tune_directory(const std::string& dir, const control::TuneResult& result);

void register_model_command(CLI::App& app);
void register_verify_plant_command(CLI::App& app);
void register_attitude_errors_command(CLI::App& app);
void register_plan_command(CLI::App& app);
void register_qp_command(CLI::App& app);
void register_run_command(CLI::App& app);
void register_montecarlo_commands(CLI::App& app);  // montecarlo and montecarlo-merge
void register_report_command(CLI::App& app);
void register_sweep_commands(CLI::App& app);  // sweep and sweep-merge
void register_tune_command(CLI::App& app);
void register_compare_commands(CLI::App& app);  // compare and compare-merge
/// Every subcommand, in the order of `ocplab --help`.
void register_commands(CLI::App& app);

/// A Python 3 with matplotlib and numpy for the report ("" if none; tried lists the candidates).
std::string find_report_python(std::vector<std::string>* tried = nullptr);

}  // namespace ocplab::apps
