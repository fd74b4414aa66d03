// `ocplab tune`: NMPC weights tuned in closed loop by NLopt's derivative-free
// algorithms (docs/tuning.md).  Each evaluation is a whole closed-loop run of the
// scenario with the weights overridden; the metric is documented below.
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "apps/command_support.hpp"
#include "apps/commands.hpp"
#include "control/plan_cache.hpp"
#include "control/run_files.hpp"
#include "control/sweep.hpp"
#include "backends/nlopt/derivative_free.hpp"
#include "control/experiment.hpp"

namespace ocplab::apps {
namespace {

/// The closed-loop metric: "tracking" J = (p_rms / 1 mm)^2 + (att_rms / 1e-3)^2;
/// "tracking_effort" adds the energy in N^2 s.  A run that does not succeed scores 1e6.
double metric_of(const std::string& metric, const control::ExperimentResult& r) {
  if (!r.status.ok()) return 1e6;
  const double p = r.summary.error("p").rms / 1e-3, a = r.summary.error(control::kAttitudeLabel).rms / 1e-3;
  double j = p * p + a * a;
  if (metric == "tracking_effort") j += r.summary.energy;
  return std::isfinite(j) ? j : 1e6;
}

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

}  // namespace

void register_tune_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("tune", "NMPC weights tuned in closed loop (NLopt BOBYQA or COBYLA): DIR/tune.json, "
                                         "DIR/tune.csv, DIR/tuned.yaml");
  static std::string scenario_arg, out, algorithm = "bobyqa", metric = "tracking", cache = "results/.plan_cache";
  static std::vector<std::string> params;
  static int max_evals = 40;
  static double lower = 1e-2, upper = 1e4;
  cmd->add_option("scenario", scenario_arg, "Scenario file or shipped name")->required();
  cmd->add_option("--param", params, "A weight to tune (a positive scenario number: controller.W_p, ...); repeat")
      ->required();
  cmd->add_option("--algorithm", algorithm, "bobyqa | cobyla (default bobyqa; one parameter uses cobyla)");
  cmd->add_option("--metric", metric, "tracking | tracking_effort (default tracking, docs/tuning.md)");
  cmd->add_option("--max-evals", max_evals, "Closed-loop runs at most (default 40)");
  cmd->add_option("--lower", lower, "Lower bound of every weight (default 1e-2)");
  cmd->add_option("--upper", upper, "Upper bound of every weight (default 1e4)");
  cmd->add_option("--out", out, "Output directory (default: results/tune_<scenario>)");
  cmd->add_option("--plan-cache", cache, "Directory of cached plans (default: results/.plan_cache)");
  cmd->callback([] {
    run_guarded([] {
      const problems::Scenario base = problems::load_scenario(problems::resolve_scenario(scenario_arg));
      if (metric != "tracking" && metric != "tracking_effort") {
        throw core::ValidationError("--metric", "must be tracking or tracking_effort (got '" + metric + "')");
      }
      if (!(lower > 0.0 && upper > lower)) throw core::ValidationError("--lower", "needs 0 < lower < upper");
      std::vector<double> x0, lo, hi;
      for (const std::string& p : params) {
        const double v = current_value(base, p);
        if (!(v > 0.0)) throw core::ValidationError("--param " + p, "must be positive to tune in log scale");
        (void)control::apply_overrides(base, {{p, "1"}});  // the key must be one the loader takes
        x0.push_back(std::log10(std::clamp(v, lower, upper)));
        lo.push_back(std::log10(lower));
        hi.push_back(std::log10(upper));
      }
      backends::nlopt::DerivativeFreeOptions opt;
      opt.algorithm = algorithm;
      opt.max_evaluations = max_evals;
      opt.validate();
      const std::string dir = out.empty() ? "results/tune_" + base.name : out;
      control::make_directory(dir);
      control::PlanCacheOptions cache_options;
      cache_options.directory = cache;
      std::map<std::string, backends::OcpResult> plans;
      const control::PlanProvider planner = [&](const problems::Scenario& s) {
        const std::string key = control::plan_key(s);
        auto it = plans.find(key);
        if (it == plans.end()) it = plans.emplace(key, control::cached_plan(s, cache_options)).first;
        return it->second;
      };
      const auto overrides_of = [&](const std::vector<double>& x) {
        control::Overrides o;
        char buf[40];
        for (std::size_t i = 0; i < params.size(); ++i) {
          std::snprintf(buf, sizeof buf, "%.10g", std::pow(10.0, x[i]));
          o.emplace_back(params[i], buf);
        }
        return o;
      };
      std::string csv = "evaluation";
      for (const std::string& p : params) csv += "," + p;
      csv += ",metric,status,p_rms,att_rms,energy\n";
      int evaluation = 0;
      std::printf("tune %s: %zu weights, %s, metric %s, at most %d closed-loop runs\n", base.name.c_str(),
                  params.size(), algorithm.c_str(), metric.c_str(), max_evals);
      const auto f = [&](const std::vector<double>& x) {
        const control::Overrides o = overrides_of(x);
        const control::ExperimentResult r = control::run_experiment(control::apply_overrides(base, o), planner);
        const double j = metric_of(metric, r);
        char buf[200];
        csv += std::to_string(evaluation);
        for (const auto& kv : o) csv += "," + kv.second;
        std::snprintf(buf, sizeof buf, ",%.10g,%s,%.6g,%.6g,%.6g\n", j, std::string(core::to_string(r.status.code)).c_str(),
                      r.summary.error("p").rms, r.summary.error(control::kAttitudeLabel).rms, r.summary.energy);
        csv += buf;
        std::printf("  %3d  J %.6g  p_rms %.3g mm  att_rms %.3g  %s\n", evaluation, j, 1e3 * r.summary.error("p").rms,
                    r.summary.error(control::kAttitudeLabel).rms, std::string(core::to_string(r.status.code)).c_str());
        std::fflush(stdout);
        ++evaluation;
        return j;
      };
      const backends::nlopt::DerivativeFreeResult res = backends::nlopt::minimize(f, x0, lo, hi, opt);
      const double baseline = res.history.front().f;  // the first evaluation is the scenario's own weights
      nlohmann::json j;
      j["scenario"] = base.name;
      j["metric"] = metric;
      j["metric_definition"] = metric == "tracking" ? "(p_rms / 1 mm)^2 + (att_rms / 1e-3)^2"
                                                    : "(p_rms / 1 mm)^2 + (att_rms / 1e-3)^2 + energy [N^2 s]";
      j["algorithm"] = algorithm;
      j["evaluations"] = res.history.size();
      j["status"] = std::string(core::to_string(res.status.code));
      j["baseline_metric"] = baseline;
      j["best_metric"] = res.f;
      j["improvement"] = baseline > 0.0 ? 1.0 - res.f / baseline : 0.0;
      nlohmann::json ps = nlohmann::json::array();
      for (std::size_t i = 0; i < params.size(); ++i) {
        ps.push_back({{"key", params[i]}, {"initial", std::pow(10.0, x0[i])}, {"best", std::pow(10.0, res.x[i])}});
      }
      j["params"] = ps;
      control::write_file_atomically(dir + "/tune.csv", csv);
      control::write_file_atomically(dir + "/tune.json", j.dump(2) + "\n");
      control::write_file_atomically(dir + "/tuned.yaml", problems::scenario_yaml(control::apply_overrides(base, overrides_of(res.x))));
      std::printf("best J %.6g (scenario's weights %.6g, %.1f %% better) after %zu runs; wrote %s/tune.json, tune.csv, "
                  "tuned.yaml\n",
                  res.f, baseline, 100.0 * j["improvement"].get<double>(), res.history.size(), dir.c_str());
      return 0;
    });
  });
}

}  // namespace ocplab::apps
