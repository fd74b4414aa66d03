#include "control/plan_output.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "control/compare.hpp"
#include "control/run_files.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

nlohmann::json number(double v) { return finite_or_null(v); }

}  // namespace

// JSON numbers must be finite; NaN/inf (e.g. a solver that never started) become null.
nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

std::string plan_csv(const core::Model& model, const core::Trajectory& t) {
  std::string out = "t";
  for (const std::string& n : model.state_names()) out += "," + n;
  for (const std::string& n : model.input_names()) out += "," + n;
  out += "\n";
  char buf[40];
  const Eigen::Index knots = t.x.cols();
  for (Eigen::Index k = 0; k < knots; ++k) {
    std::snprintf(buf, sizeof buf, "%.6f", t.t[static_cast<std::size_t>(k)]);
    out += buf;
    for (Eigen::Index i = 0; i < t.x.rows(); ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", t.x(i, k));
      out += buf;
    }
    const Eigen::Index ku = std::min<Eigen::Index>(k, t.u.cols() - 1);
    for (Eigen::Index i = 0; i < t.u.rows(); ++i) {
      std::snprintf(buf, sizeof buf, ",%.17g", t.u(i, ku));
      out += buf;
    }
    out += "\n";
  }
  return out;
}

nlohmann::json plan_json(const problems::Scenario& scenario, const core::Ocp& ocp, const backends::OcpResult& r) {
  const backends::NlpSummary& s = r.summary;
  nlohmann::json j;
  j["status"] = std::string(core::to_string(s.status.code));
  j["message"] = s.status.message;
  j["backend"] = s.backend;
  j["transcription"] = r.transcription;
  j["iterations"] = s.iterations;
  if (s.outer_iterations >= 0) j["al_outer_iterations"] = s.outer_iterations;
  if (s.projection_iterations >= 0) j["projection_iterations"] = s.projection_iterations;
  j["cost"] = number(s.cost);
  j["c_max"] = number(s.c_max);
  if (ocp.has_soft_constraints()) j["max_slack"] = number(s.max_slack);  // planner.soft's accepted violation
  j["kkt"] = number(s.kkt);
  j["solve_time_s"] = s.solve_time_s;
  j["knots"] = ocp.horizon() + 1;
  j["dt"] = scenario.dt;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.file;
  const bool has_traj = r.trajectory.x.cols() == ocp.horizon() + 1;
  // The plan's duration: horizon.free_time's optimized T (dt = T / N), else (knots - 1) dt.
  j["final_time_s"] = has_traj && !r.trajectory.t.empty() ? number(r.trajectory.t.back()) : nlohmann::json(nullptr);
  j["free_time"] = scenario.free_time.has_value();
  if (scenario.free_time && has_traj && !r.trajectory.t.empty()) j["dt"] = r.trajectory.t.back() / ocp.horizon();
  j["min_obstacle_clearance_m"] =
      has_traj && !ocp.obstacles().empty() ? number(ocp.min_obstacle_clearance(r.trajectory.x)) : nlohmann::json(nullptr);
  j["state_names"] = ocp.model().state_names();
  j["input_names"] = ocp.model().input_names();
  nlohmann::json log = nlohmann::json::array();
  for (const backends::IterationRecord& it : s.iteration_log) {
    log.push_back({{"iteration", it.iteration},
                   {"objective", number(it.objective)},
                   {"primal_infeasibility", number(it.primal_infeasibility)},
                   {"dual_infeasibility", number(it.dual_infeasibility)},
                   {"time_s", it.time_s}});
  }
  j["iterations_log"] = log;
  return j;
}

backends::SolverConfig planner_config(const problems::Scenario& scenario, const std::string& backend,
                                      const std::string& transcription) {
  // The scenario's transcription and options belong to its backend: another backend
  // gets its own defaults.
  const bool scenario_backend = backend.empty() || backend == scenario.planner.backend;
  backends::SolverConfig config;
  config.transcription = !transcription.empty() ? transcription
                         : scenario_backend     ? scenario.planner.transcription
                                                : std::string();
  if (scenario_backend) config.options = scenario.planner.options;
  return config;
}

nlohmann::json warm_start_json(const core::Ocp& ocp, const backends::OcpResult& result) {
  const backends::NlpSolution& n = result.nlp;
  return {{"backend", result.summary.backend},
          {"transcription", result.transcription},
          {"knots", ocp.horizon() + 1},
          {"nx", ocp.nx()},
          {"nu", ocp.nu()},
          {"z", n.z},
          {"lambda", n.lambda},
          {"z_lower_multipliers", n.z_lower_multipliers},
          {"z_upper_multipliers", n.z_upper_multipliers}};
}

backends::OcpResult read_warm_start(const std::string& dir, const core::Ocp& ocp, const core::Trajectory& grid,
                                    const std::string& backend) {
  const std::string field = "--warm-start";
  const std::string csv = dir + "/plan.csv", json = dir + "/warm_start.json";
  for (const std::string& f : {csv, json}) {
    if (!std::filesystem::is_regular_file(f)) {
      throw core::ValidationError(field, f + " does not exist (a directory written by a successful `ocplab plan`)");
    }
  }
  nlohmann::json doc;
  try {
    std::ifstream in(json);
    doc = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw core::ValidationError(field, json + ": not JSON: " + e.what());
  }
  const auto need = [&](const char* key) -> const nlohmann::json& {
    if (!doc.is_object() || !doc.contains(key)) throw core::ValidationError(field, json + ": no \"" + std::string(key) + "\"");
    return doc.at(key);
  };
  backends::OcpResult warm;
  try {
    warm.summary.backend = need("backend").get<std::string>();
    warm.transcription = need("transcription").get<std::string>();
    const int knots = need("knots").get<int>(), nx = need("nx").get<int>(), nu = need("nu").get<int>();
    const auto fits = [&](const char* what, int got, int want) {
      if (got != want) {
        throw core::ValidationError(field, json + ": " + what + " " + std::to_string(got) + ", the problem has " +
                                               std::to_string(want));
      }
    };
    fits("knots", knots, ocp.horizon() + 1);
    fits("nx", nx, ocp.nx());
    fits("nu", nu, ocp.nu());
    if (warm.summary.backend != backend) {
      throw core::ValidationError(field, json + ": written by backend " + warm.summary.backend +
                                             ", this solve uses " + backend + " (use --guess " + csv + ")");
    }
    warm.nlp.z = need("z").get<std::vector<double>>();
    warm.nlp.lambda = need("lambda").get<std::vector<double>>();
    warm.nlp.z_lower_multipliers = need("z_lower_multipliers").get<std::vector<double>>();
    warm.nlp.z_upper_multipliers = need("z_upper_multipliers").get<std::vector<double>>();
  } catch (const nlohmann::json::exception& e) {
    throw core::ValidationError(field, json + ": " + e.what());
  }
  for (const auto* v : {&warm.nlp.z, &warm.nlp.lambda, &warm.nlp.z_lower_multipliers, &warm.nlp.z_upper_multipliers}) {
    for (const double x : *v) {
      if (!std::isfinite(x)) throw core::ValidationError(field, json + ": a vector holds a non-finite value");
    }
  }
  warm.trajectory = read_guess_csv(csv, ocp, grid);
  warm.summary.status = core::Status::Success();
  return warm;
}

bool write_plan_directory(const std::string& dir, const problems::Scenario& scenario, const core::Ocp& ocp,
                          const backends::OcpResult& result) {
  make_directory(dir);
  const std::string csv_path = dir + "/plan.csv", warm_path = dir + "/warm_start.json";
  const bool usable = result.summary.status.ok() && result.trajectory.x.cols() == ocp.horizon() + 1;
  if (usable) {
    write_file_atomically(csv_path, plan_csv(ocp.model(), result.trajectory));
    write_file_atomically(warm_path, warm_start_json(ocp, result).dump() + "\n");
  } else {
    std::filesystem::remove(csv_path);
    std::filesystem::remove(warm_path);
  }
  write_file_atomically(dir + "/plan.json", plan_json(scenario, ocp, result).dump(2) + "\n");
  return usable;
}

}  // namespace ocplab::control
