#pragma once
// `ocplab montecarlo`: seeded closed-loop runs of one scenario under random
// perturbations and injected faults, each in its own process so that a crash is
// counted rather than fatal (docs/reliability.md).
//
// Run i draws, from a generator seeded by (seed, i):
//   - an initial-state error: dp ~ N(0, 5 cm), dv ~ N(0, 2 cm/s), dtheta ~ N(0, 0.02 rad),
//     dw ~ N(0, 0.01 rad/s) per component;
//   - a payload mass and inertia scale ~ U(0.7, 1.3) (plants with payload bodies);
//   - a constant disturbance force ~ N(0, 0.03 N) and torque ~ N(0, 0.003 N m) per axis
//     on the first vehicle;
//   - measurement noise 1 mm, 1 mm/s, 1 mrad, 1 mrad/s;
//   - with probability `fault_probability`, one fault of a uniformly drawn kind, starting
//     uniformly in [10 %, 70 %] of the run for 0.3-2 s (a stuck rotor up to 3 s; a stall
//     of twice the deadline).
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/scenario.hpp"
#include "control/experiment.hpp"

namespace ocplab::control {

struct MonteCarloOptions {
  int runs = 100;
  unsigned long long seed = 1;
  int jobs = 1;
  double deadline_s = 0.0;  // the controllers' feedback deadline; 0: the scenario's, else ts / 4
  double fault_probability = 0.5;
  double recovery_error_m = 0.05;  // recovered: back on the QP solution and e_p below this
  /// Shard K of M (1 <= K <= M): only the runs i with i % M == K - 1, with the draws of
  /// the whole campaign (run i always draws from (seed, i)).
  int shard = 1, shards = 1;
  /// Called in the parent after each finished run (progress display); may be empty.
  std::function<void(int done, int total)> progress{};
  /// Called in the child process before its run (tests use it to crash a run); may be empty.
  std::function<void(int index)> child_hook{};
};

/// The perturbation of run `index` (deterministic in seed and index).
Perturbation draw_perturbation(const problems::Scenario& scenario, unsigned long long seed, int index,
                                    double deadline_s, double fault_probability);

/// One run's figures (what a child process reports).
struct MonteCarloRun {
  int index = 0;
  std::string status;        // the run's status, or "crash"
  std::string message;
  std::string fault;         // the injected fault's kind, "" for none
  int steps = 0;
  int fallback_steps = 0;    // records whose control did not come from the QP solution
  int infeasible_open_loop_steps = 0;  // of those, the ones whose QP was infeasible (status qp_infeasible)
  int relaxed_steps = 0;     // records solved in elastic mode (an infeasible QP relaxed, closed loop)
  int soft_active_steps = 0; // records whose QP let a soft row give way (max_slack above kSoftActiveSlack)
  double max_slack = 0.0;    // the largest slack accepted by any record's QP
  int recovery_steps = -1;   // ticks from the fault's end to recovery (-1: no fault, or never)
  bool recovered = true;     // false: a fault whose run never recovered
  int silent_nan = 0;        // records with a non-finite control or state marked usable
  double p_rms = 0.0, p_max = 0.0, att_max = 0.0, clearance = 0.0;
  double wall_time_s = 0.0;
};

/// The feedback deadline of a campaign: options.deadline_s, else the scenario's
/// controller.deadline_s, else ts / 4 (checked: positive and below ts).
double campaign_deadline(const problems::Scenario& scenario, const MonteCarloOptions& options);
/// Throws ValidationError naming runs, jobs, fault_probability, deadline or shard when the
/// options cannot run a campaign on this scenario (called before anything is written).
void check_campaign(const problems::Scenario& scenario, const MonteCarloOptions& options);

/// The run indices of shard K of M of a campaign of `runs` runs: i % M == K - 1, ascending
/// (empty when K > runs).
std::vector<int> shard_runs(int runs, int shard, int shards);

/// What defines a campaign, the fields a merge checks equal in every shard: scenario (name),
/// scenario_digest (hash of the resolved scenario), runs, seed, deadline_s,
/// fault_probability, recovery_error_m.
nlohmann::json campaign_identity(const problems::Scenario& scenario, const MonteCarloOptions& options);

/// montecarlo_summary.json: the campaign's identity, "shard" ("K/M"), "shard_runs" and the
/// figures over `runs` (status_counts, crashes, fallback_steps, recovery_steps, tracking,
/// faults, ...).  The one function behind a campaign's, a shard's and a merge's summary.
nlohmann::json monte_carlo_summary(const nlohmann::json& identity, int shard, int shards,
                                   const std::vector<MonteCarloRun>& runs);

/// The perturbation as JSON (perturbation.json of a replayed run).
nlohmann::json perturbation_json(const Perturbation& perturbation);

/// One run's figures as JSON (what a child process reports; run.json of a replay).
nlohmann::json monte_carlo_run_json(const MonteCarloRun& run);

/// The figures of one finished experiment.
MonteCarloRun summarize_run(int index, const Perturbation& perturbation, const ExperimentResult& result,
                            double recovery_error_m);

/// Runs the runs of the shard (forked, `jobs` at a time) and returns the summary JSON
/// ("runs", "status_counts", "fallback_steps", "recovery_steps" {median, p99, count,
/// not_recovered}, "tracking", "crashes", "silent_nan", "faults"); `runs_out`
/// receives the per-run figures.
nlohmann::json run_monte_carlo(const problems::Scenario& scenario, const PlanProvider& planner,
                               const MonteCarloOptions& options, std::vector<MonteCarloRun>* runs_out = nullptr);

/// Run `index` of the campaign (seed, deadline and fault probability of `options`)
/// again, in this process and without a fork, with its whole result: the same
/// perturbation as in the campaign and so, up to timing (the deadline is measured
/// on the wall clock), the same run.
struct MonteCarloReplay {
  Perturbation perturbation;
  ExperimentResult result;
  MonteCarloRun run;
};
MonteCarloReplay replay_monte_carlo_run(const problems::Scenario& scenario, const PlanProvider& planner,
                                        const MonteCarloOptions& options, int index);

/// runs.csv: one row per run.
std::string monte_carlo_csv(const std::vector<MonteCarloRun>& runs);

/// runs.jsonl: one monte_carlo_run_json per line, at full precision (what a merge reads;
/// runs.csv rounds to 6 digits).
std::string monte_carlo_jsonl(const std::vector<MonteCarloRun>& runs);

/// The files of a campaign directory: runs.jsonl, runs.csv, then montecarlo_summary.json
/// (each written atomically; the summary last, so its presence means the others are whole).
void write_monte_carlo_directory(const std::string& dir, const nlohmann::json& summary,
                                 const std::vector<MonteCarloRun>& runs);

/// `ocplab montecarlo-merge`: joins the shard directories of one campaign.  Throws
/// ValidationError (nothing written) for a directory without the files, a shard of another
/// campaign (naming the differing identity field), a run outside its shard, and runs missing
/// or repeated (naming their indices).  `runs_out` receives the runs by index; the summary
/// is monte_carlo_summary(identity, 1, 1, runs), as the unsharded campaign's.
nlohmann::json merge_monte_carlo(const std::vector<std::string>& dirs, std::vector<MonteCarloRun>* runs_out);

}  // namespace ocplab::control
