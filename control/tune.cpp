#include "control/tune.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/validation.hpp"

namespace ocplab::control {
namespace {

/// The scenario's current value of a key (from the resolved scenario).
double current_value(const problems::Scenario& s, const std::string& key) {
  YAML::Node node = YAML::Load(problems::scenario_yaml(s));
  std::stringstream ss(key);
  for (std::string part; std::getline(ss, part, '.');) {
    if (!node.IsMap() || !node[part]) throw core::ValidationError("--param " + key, "not a key of the scenario");
    node.reset(node[part]);
  }
  try {
    return node.as<double>();
  } catch (const YAML::Exception&) {
    throw core::ValidationError("--param " + key, "not a number in the scenario");
  }
}

/// The weights of a point of the search (log10) as scenario overrides.
Overrides overrides_of(const std::vector<std::string>& params, const std::vector<double>& x) {
  Overrides o;
  char buf[40];
  for (std::size_t i = 0; i < params.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.10g", std::pow(10.0, x[i]));
    o.emplace_back(params[i], buf);
  }
  return o;
}

}  // namespace

double tune_metric(const std::string& metric, const ExperimentResult& r) {
  if (!r.status.ok()) return 1e6;
  const double p = r.summary.error("p").rms / 1e-3, a = r.summary.error(kAttitudeLabel).rms / 1e-3;
  double j = p * p + a * a;
  if (metric == "tracking_effort") j += r.summary.energy;
  return std::isfinite(j) ? j : 1e6;
}

TuneProblem make_tune_problem(const problems::Scenario& base, const TuneOptions& options) {
  const std::string& metric = options.metric;
  if (metric != "tracking" && metric != "tracking_effort") {
    throw core::ValidationError("--metric", "must be tracking or tracking_effort (got '" + metric + "')");
  }
  const double lower = options.lower, upper = options.upper;
  if (!(lower > 0.0 && upper > lower)) throw core::ValidationError("--lower", "needs 0 < lower < upper");
  TuneProblem problem{base, options, {}, {}, {}, {}};
  for (const std::string& p : options.params) {
    const double v = current_value(base, p);
    if (!(v > 0.0)) throw core::ValidationError("--param " + p, "must be positive to tune in log scale");
    (void)apply_overrides(base, {{p, "1"}});  // the key must be one the loader takes
    problem.x0.push_back(std::log10(std::clamp(v, lower, upper)));
    problem.lower.push_back(std::log10(lower));
    problem.upper.push_back(std::log10(upper));
  }
  problem.search.algorithm = options.algorithm;
  problem.search.max_evaluations = options.max_evaluations;
  problem.search.validate();
  return problem;
}

TuneResult tune_weights(const TuneProblem& problem, const PlanProvider& planner,
                        const std::function<void(const TuneEvaluation&)>& on_evaluation) {
  const std::vector<std::string>& params = problem.options.params;
  const std::string& metric = problem.options.metric;
  TuneResult out;
  std::string& csv = out.csv;
  csv = "evaluation";
  for (const std::string& p : params) csv += "," + p;
  csv += ",metric,status,p_rms,att_rms,energy\n";
  int evaluation = 0;
  const auto f = [&](const std::vector<double>& x) {
    const Overrides o = overrides_of(params, x);
    const ExperimentResult r = run_experiment(apply_overrides(problem.base, o), planner);
    const double j = tune_metric(metric, r);
    char buf[200];
    csv += std::to_string(evaluation);
    for (const auto& kv : o) csv += "," + kv.second;
    std::snprintf(buf, sizeof buf, ",%.10g,%s,%.6g,%.6g,%.6g\n", j, std::string(core::to_string(r.status.code)).c_str(),
                  r.summary.error("p").rms, r.summary.error(kAttitudeLabel).rms, r.summary.energy);
    csv += buf;
    if (on_evaluation) on_evaluation(TuneEvaluation{evaluation, j, &r});
    ++evaluation;
    return j;
  };
  const backends::nlopt::DerivativeFreeResult res =
      backends::nlopt::minimize(f, problem.x0, problem.lower, problem.upper, problem.search);
  out.baseline = res.history.front().f;  // the first evaluation is the scenario's own weights
  out.best = res.f;
  out.evaluations = static_cast<int>(res.history.size());
  nlohmann::json& j = out.summary;
  j["scenario"] = problem.base.name;
  j["metric"] = metric;
  j["metric_definition"] = metric == "tracking" ? "(p_rms / 1 mm)^2 + (att_rms / 1e-3)^2"
                                                : "(p_rms / 1 mm)^2 + (att_rms / 1e-3)^2 + energy [N^2 s]";
  j["algorithm"] = problem.options.algorithm;
  j["evaluations"] = res.history.size();
  j["status"] = std::string(core::to_string(res.status.code));
  j["baseline_metric"] = out.baseline;
  j["best_metric"] = res.f;
  j["improvement"] = out.baseline > 0.0 ? 1.0 - res.f / out.baseline : 0.0;
  nlohmann::json ps = nlohmann::json::array();
  for (std::size_t i = 0; i < params.size(); ++i) {
    ps.push_back({{"key", params[i]}, {"initial", std::pow(10.0, problem.x0[i])}, {"best", std::pow(10.0, res.x[i])}});
  }
  j["params"] = ps;
  out.tuned = apply_overrides(problem.base, overrides_of(params, res.x));
  return out;
}

}  // namespace ocplab::control
