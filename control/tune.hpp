#pragma once
// `ocplab tune`: NMPC weights tuned in closed loop by NLopt's derivative-free
// algorithms (docs/tuning.md).  Each evaluation is a whole closed-loop run of the
// scenario with the weights overridden; the search runs in log10 of the weights.
//
// The metric: "tracking" J = (p_rms / 1 mm)^2 + (att_rms / 1e-3)^2;
// "tracking_effort" adds the energy in N^2 s.  A run that does not succeed scores 1e6.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "backends/nlopt/derivative_free.hpp"
#include "control/experiment.hpp"
#include "control/sweep.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

struct TuneOptions {
  std::vector<std::string> params;   // the weights: positive scenario numbers (controller.W_p, ...)
  std::string algorithm = "bobyqa";  // bobyqa | cobyla (one parameter uses cobyla)
  std::string metric = "tracking";   // tracking | tracking_effort
  int max_evaluations = 40;          // closed-loop runs at most
  double lower = 1e-2;               // bounds of every weight
  double upper = 1e4;
};

/// The closed-loop metric of one run (see above).
double tune_metric(const std::string& metric, const ExperimentResult& result);

/// A checked tuning problem: the base scenario, the options and the search box in log10
/// of the weights (x0: the scenario's own weights, clamped into [lower, upper]).
struct TuneProblem {
  problems::Scenario base;
  TuneOptions options;
  backends::nlopt::DerivativeFreeOptions search;
  std::vector<double> x0, lower, upper;
};

/// Checks the options against the scenario (metric, bounds, every key a positive number
/// the loader takes, algorithm and budget) and builds the problem; throws
/// core::ValidationError naming the option ("--metric", "--lower", "--param <key>", ...).
TuneProblem make_tune_problem(const problems::Scenario& base, const TuneOptions& options);

/// One finished evaluation (for a progress line).
struct TuneEvaluation {
  int index = 0;
  double metric = 0.0;
  const ExperimentResult* result = nullptr;
};

struct TuneResult {
  nlohmann::json summary;   // tune.json: scenario, metric and its definition, algorithm, evaluations, status,
                            // baseline_metric, best_metric, improvement, params [{key, initial, best}]
  std::string csv;          // tune.csv: one row per evaluation
  problems::Scenario tuned; // the base scenario with the best weights (tuned.yaml)
  double baseline = 0.0;    // the first evaluation's metric: the scenario's own weights
  double best = 0.0;
  int evaluations = 0;
};

/// Runs the search: every evaluation a closed-loop run of the scenario with the weights
/// overridden, plans from `planner`; `on_evaluation` (may be empty) after each one.
TuneResult tune_weights(const TuneProblem& problem, const PlanProvider& planner,
                        const std::function<void(const TuneEvaluation&)>& on_evaluation = {});

}  // namespace ocplab::control
