#pragma once
// The files of `ocplab run`: steps.csv (one row per controller and tick) and
// summary.json (status and the figures of the run).  docs/experiments.md lists
// every column and key.
#include <nlohmann/json.hpp>
#include <string>

#include "problems/scenario.hpp"
#include "control/experiment.hpp"

namespace ocplab::control {

/// The per-step log as columns, one row per controller and tick: t, phase, controller,
/// the true state (state names), the reference (ref_<name>), e_<label> of every error,
/// the applied inputs u1..um [N] (and the family's report unit, e.g. rpm1..rpmm),
/// delay_s, feedback_s, preparation_s, kkt, objective, qp_iterations,
/// active_set_iterations, fast_path, status, source, max_slack.  Numbers are kept at full
/// precision; a cell a record does not have (an error label or input of another phase's
/// model) is NaN and marked missing.  steps.csv and the Python module's RunResult.steps are both this table.
struct StepTable {
  enum class Kind { time, integer, real, optional_real, text };
  struct Column {
    std::string name;
    Kind kind = Kind::real;
    std::vector<double> values;      // every kind but text
    std::vector<std::string> texts;  // text
    std::vector<bool> missing;       // optional_real: the record has no such cell (values: NaN)
  };
  std::vector<Column> columns;
  std::size_t rows = 0;
};
StepTable steps_table(const problems::Scenario& scenario, const ExperimentResult& result);
/// steps_table as CSV: t with 6 decimals, integers as integers, numbers with 10
/// significant digits, a missing optional cell empty.
std::string steps_csv(const StepTable& table);
std::string steps_csv(const problems::Scenario& scenario, const ExperimentResult& result);

/// predictions.csv: t, phase, controller, stage, t_stage, px, py, pz of every
/// controller's predicted positions after each feedback (Fig. 6.6).
std::string predictions_csv(const problems::Scenario& scenario, const ExperimentResult& result);

/// "status", "message", "scenario", "steps", "simulated_s", "wall_time_s",
/// "tracking" {p_rms, p_max, v_rms, v_max, att_rms, att_max, w_rms, w_max},
/// "feedback_delay_s" {mean, p50, p99, max}, "feedback_time_s", "preparation_s",
/// "min_obstacle_clearance_m" (null without obstacles), "energy" (N^2 s),
/// "non_optimal_steps", "overruns", "max_qp_iterations", "plant" (the integrator's counters:
/// advances, restarts, lag_switches, steps, rhs_evals, jacobian_evals, error_test_fails,
/// nonlinear_conv_fails, failures), "phases", "grasp" (or null), "plans".
/// A set-point run's response to its last step of the position reference (controller 0):
/// {t_step, step_m, overshoot (largest excursion past the target along the step, as a
/// fraction of it), band, settling_time_s (from the step until e_p stays within band x step;
/// null if it does not by the end)}; null without a step.
nlohmann::json step_response_json(const ExperimentResult& r, double band = 0.02);

nlohmann::json summary_json(const problems::Scenario& scenario, const ExperimentResult& result,
                            const nlohmann::json& plans);

/// Removes the result files of an earlier run from dir (so none outlives this run).
void clear_run_directory(const std::string& dir);
/// Writes a finished run: steps.csv and predictions.csv when it succeeded
/// (steps_partial.csv when not), summary.json; run.yaml is written by the caller
/// before the run.  Returns the summary.
nlohmann::json write_run_directory(const std::string& dir, const problems::Scenario& scenario,
                                   const ExperimentResult& result, const nlohmann::json& plans);

}  // namespace ocplab::control
