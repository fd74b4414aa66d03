#include "control/plan_cache.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "control/plan_output.hpp"
#include "control/run_files.hpp"
#include "core/option_table.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

namespace fs = std::filesystem;
// v2: the key hashes planning_yaml() (v1 hashed a hand-kept list of fields).
constexpr const char* kCacheFormat = "ocplab-plan-cache v2";

}  // namespace

std::string plan_key(const problems::Scenario& s) {
  return core::hex64(core::fnv1a(std::string(kCacheFormat) + "\n" + problems::planning_yaml(s)));
}

core::Trajectory read_plan_csv(const std::string& path, const core::Model& model) {
  std::ifstream in(path);
  if (!in) throw core::ValidationError(path, "cannot read the plan");
  std::vector<std::string> expected{"t"};
  for (const std::string& n : model.state_names()) expected.push_back(n);
  for (const std::string& n : model.input_names()) expected.push_back(n);
  std::string line;
  if (!std::getline(in, line)) throw core::ValidationError(path + ":1", "empty file");
  {
    std::stringstream ss(line);
    std::string name;
    std::size_t c = 0;
    while (std::getline(ss, name, ',')) {
      if (c >= expected.size() || name != expected[c]) {
        throw core::ValidationError(path + ":1", "column " + std::to_string(c + 1) + " is '" + name + "', expected '" +
                                                     (c < expected.size() ? expected[c] : std::string("(none)")) + "'");
      }
      ++c;
    }
    if (c != expected.size()) {
      throw core::ValidationError(path + ":1", "expected " + std::to_string(expected.size()) + " columns, got " +
                                                   std::to_string(c));
    }
  }
  const int nx = model.nx(), nu = model.nu();
  std::vector<double> t;
  std::vector<std::vector<double>> rows;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty()) continue;
    std::vector<double> row;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) {
      std::size_t used = 0;
      double v = 0.0;
      try {
        v = std::stod(cell, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != cell.size() || !std::isfinite(v)) {
        throw core::ValidationError(path + ":" + std::to_string(lineno),
                                    "column " + std::to_string(row.size() + 1) + ": not a finite number '" + cell + "'");
      }
      row.push_back(v);
    }
    if (row.size() != expected.size()) {
      throw core::ValidationError(path + ":" + std::to_string(lineno), "expected " + std::to_string(expected.size()) +
                                                                           " values, got " + std::to_string(row.size()));
    }
    if (!t.empty() && !(row[0] > t.back())) {
      throw core::ValidationError(path + ":" + std::to_string(lineno), "times must increase");
    }
    t.push_back(row[0]);
    rows.push_back(std::move(row));
  }
  if (rows.size() < 2) throw core::ValidationError(path, "a plan needs at least two knots");
  core::Trajectory traj;
  traj.t = t;
  const Eigen::Index m = static_cast<Eigen::Index>(rows.size());
  traj.x.resize(nx, m);
  traj.u.resize(nu, m - 1);
  for (Eigen::Index k = 0; k < m; ++k) {
    const std::vector<double>& r = rows[static_cast<std::size_t>(k)];
    for (int i = 0; i < nx; ++i) traj.x(i, k) = r[static_cast<std::size_t>(1 + i)];
    if (k + 1 < m) {
      for (int i = 0; i < nu; ++i) traj.u(i, k) = r[static_cast<std::size_t>(1 + nx + i)];
    }
  }
  return traj;
}

backends::OcpResult cached_plan(const problems::Scenario& s, const PlanCacheOptions& options, bool* hit) {
  const std::string dir = options.directory + "/" + s.name + "-" + plan_key(s);
  const std::string csv = dir + "/plan.csv", json = dir + "/plan.json";
  const core::Ocp ocp = problems::build_planning_ocp(s);
  std::error_code ec;
  if (hit) *hit = false;
  if (options.use_cache && fs::is_regular_file(csv, ec) && fs::is_regular_file(json, ec)) {
    try {
      backends::OcpResult r;
      r.trajectory = read_plan_csv(csv, ocp.model());
      std::ifstream in(json);
      const nlohmann::json j = nlohmann::json::parse(in);
      r.summary.backend = j.at("backend").get<std::string>();
      r.summary.status.code = j.at("status").get<std::string>() == "acceptable" ? core::StatusCode::acceptable
                                                                               : core::StatusCode::success;
      r.summary.iterations = j.at("iterations").get<int>();
      r.summary.cost = j.at("cost").is_number() ? j.at("cost").get<double>() : 0.0;
      r.summary.c_max = j.at("c_max").is_number() ? j.at("c_max").get<double>() : 0.0;
      r.summary.max_slack = j.contains("max_slack") && j.at("max_slack").is_number() ? j.at("max_slack").get<double>() : 0.0;
      r.summary.solve_time_s = j.at("solve_time_s").get<double>();
      if (r.trajectory.x.cols() == ocp.horizon() + 1) {
        if (hit) *hit = true;
        return r;
      }
    } catch (const std::exception&) {
      // A damaged entry is solved again and overwritten.
    }
  }
  backends::SolverConfig config = planner_config(s, "", "");
  if (options.progress) {
    config.progress = [](const backends::IterationRecord& r) {
      std::printf("\r  planning: iteration %4d  objective %.6e  primal inf %.2e  %7.1f s", r.iteration, r.objective,
                  r.primal_infeasibility, r.time_s);
      std::fflush(stdout);
    };
  }
  auto solver = backends::make_solver(s.planner.backend, config);
  backends::OcpResult r = solver->solve(ocp, problems::initial_guess(s, ocp));
  if (options.progress) std::printf("\n");
  if (r.summary.status.ok() && r.trajectory.x.cols() == ocp.horizon() + 1) {
    make_directory(dir);
    write_file_atomically(csv, plan_csv(ocp.model(), r.trajectory));
    write_file_atomically(json, plan_json(s, ocp, r).dump(2) + "\n");
  }
  return r;
}

}  // namespace ocplab::control
