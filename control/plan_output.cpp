#include "control/plan_output.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "control/run_files.hpp"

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

bool write_plan_directory(const std::string& dir, const problems::Scenario& scenario, const core::Ocp& ocp,
                          const backends::OcpResult& result) {
  make_directory(dir);
  const std::string csv_path = dir + "/plan.csv";
  const bool usable = result.summary.status.ok() && result.trajectory.x.cols() == ocp.horizon() + 1;
  if (usable) {
    write_file_atomically(csv_path, plan_csv(ocp.model(), result.trajectory));
  } else {
    std::filesystem::remove(csv_path);
  }
  write_file_atomically(dir + "/plan.json", plan_json(scenario, ocp, result).dump(2) + "\n");
  return usable;
}

}  // namespace ocplab::control
