#include "control/run_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <limits>
#include <optional>

#include "control/plan_output.hpp"
#include "control/run_files.hpp"

#include "problems/model_family.hpp"

namespace ocplab::control {
namespace {

nlohmann::json number(double v) { return finite_or_null(v); }

nlohmann::json stats_json(const control::Stats& s) {
  return {{"mean", number(s.mean)}, {"p50", number(s.p50)}, {"p99", number(s.p99)}, {"max", number(s.max)}};
}

nlohmann::json vec3(const Eigen::Vector3d& v) { return {number(v[0]), number(v[1]), number(v[2])}; }

}  // namespace

nlohmann::json step_response_json(const ExperimentResult& r, double band) {
  // The first controller's records from the last change of its position reference on.
  std::vector<const LoopRecord*> rec;
  for (const LoopRecord& x : r.records)
    if (x.controller == 0) rec.push_back(&x);
  if (rec.size() < 2) return nullptr;
  const Eigen::Vector3d target = rec.back()->x_ref.head<3>();
  std::size_t from = rec.size() - 1;
  while (from > 0 && (rec[from - 1]->x_ref.head<3>() - target).norm() <= 1e-12) --from;
  const Eigen::Vector3d start = rec[from]->x.head<3>();
  const double size = (target - start).norm();
  if (!(size > 1e-9)) return nullptr;  // no step to respond to
  const Eigen::Vector3d d = (target - start) / size;
  double overshoot = 0.0;
  std::size_t last_outside = from;  // the last record outside the band
  bool outside = false;
  for (std::size_t i = from; i < rec.size(); ++i) {
    overshoot = std::max(overshoot, (rec[i]->x.head<3>() - target).dot(d) / size);
    if (rec[i]->e_p > band * size) {
      last_outside = i;
      outside = true;
    }
  }
  const bool settled = !outside || last_outside + 1 < rec.size();
  return {{"t_step", rec[from]->t},
          {"step_m", size},
          {"overshoot", number(overshoot)},
          {"band", band},
          {"settling_time_s",
           settled ? number((outside ? rec[last_outside + 1]->t : rec[from]->t) - rec[from]->t) : nlohmann::json(nullptr)}};
}

namespace {

}  // namespace

StepTable steps_table(const problems::Scenario& scenario, const ExperimentResult& r) {
  using Kind = StepTable::Kind;
  const std::vector<std::string> names = scenario.model.model->state_names();
  Eigen::Index m = 0;
  for (const LoopRecord& rec : r.records) m = std::max(m, rec.u.size());
  const problems::ModelFamily& family = problems::model_family(scenario.model_family);
  const std::string unit = family.report_unit();
  StepTable table;
  table.rows = r.records.size();
  auto column = [&](const std::string& name, Kind kind) -> StepTable::Column& {
    StepTable::Column& c = table.columns.emplace_back();
    c.name = name;
    c.kind = kind;
    if (kind == Kind::text) c.texts.reserve(table.rows);
    else c.values.reserve(table.rows);
    return c;
  };
  // Columns in file order; each lambda fills its column from one record.
  struct Filler {
    std::size_t column;
    std::function<void(std::size_t, StepTable::Column&)> fill;
  };
  std::vector<Filler> fillers;
  auto add = [&](const std::string& name, Kind kind, std::function<void(std::size_t, StepTable::Column&)> fill) {
    column(name, kind);
    fillers.push_back({table.columns.size() - 1, std::move(fill)});
  };
  auto real = [&](const std::string& name, Kind kind, std::function<double(std::size_t)> value) {
    add(name, kind, [value = std::move(value)](std::size_t k, StepTable::Column& c) { c.values.push_back(value(k)); });
  };
  // A cell some records lack: NaN in values, and marked missing (a NaN value is not).
  auto optional = [&](const std::string& name, std::function<std::optional<double>(std::size_t)> value) {
    add(name, Kind::optional_real, [value = std::move(value)](std::size_t k, StepTable::Column& c) {
      const std::optional<double> v = value(k);
      c.values.push_back(v.value_or(std::numeric_limits<double>::quiet_NaN()));
      c.missing.push_back(!v.has_value());
    });
  };
  const auto& rec = [&](std::size_t k) -> const LoopRecord& { return r.records[k]; };
  real("t", Kind::time, [&](std::size_t k) { return rec(k).t; });
  real("phase", Kind::integer, [&](std::size_t k) { return r.record_phase[k]; });
  add("controller", Kind::text, [&](std::size_t k, StepTable::Column& c) {
    c.texts.push_back(r.phases[static_cast<std::size_t>(r.record_phase[k])]
                          .controllers[static_cast<std::size_t>(rec(k).controller)]);
  });
  for (std::size_t i = 0; i < names.size(); ++i) {
    real(names[i], Kind::real, [&, i](std::size_t k) { return rec(k).x[static_cast<Eigen::Index>(i)]; });
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    real("ref_" + names[i], Kind::real, [&, i](std::size_t k) { return rec(k).x_ref[static_cast<Eigen::Index>(i)]; });
  }
  // By label: a later phase's model may order its groups differently (or lack one).
  for (const std::string& label : r.summary.error_labels) {
    optional("e_" + label, [&, label](std::size_t k) -> std::optional<double> {
      const std::vector<std::string>& labels = r.record_labels[static_cast<std::size_t>(r.record_phase[k])];
      const auto it = std::find(labels.begin(), labels.end(), label);
      if (it == labels.end()) return std::nullopt;
      return rec(k).errors[static_cast<std::size_t>(it - labels.begin())];
    });
  }
  for (Eigen::Index i = 0; i < m; ++i) {
    optional("u" + std::to_string(i + 1), [&, i](std::size_t k) -> std::optional<double> {
      if (i >= rec(k).u.size()) return std::nullopt;
      return rec(k).u[i];
    });
  }
  for (Eigen::Index i = 0; i < m && !unit.empty(); ++i) {
    optional(unit + std::to_string(i + 1), [&, i](std::size_t k) -> std::optional<double> {
      if (i >= rec(k).u.size()) return std::nullopt;
      return family.input_to_report_unit(rec(k).u[i]);
    });
  }
  real("delay_s", Kind::real, [&](std::size_t k) { return rec(k).delay_s; });
  real("feedback_s", Kind::real, [&](std::size_t k) { return rec(k).step.feedback_s; });
  real("preparation_s", Kind::real, [&](std::size_t k) { return rec(k).step.preparation_s; });
  real("kkt", Kind::real, [&](std::size_t k) { return rec(k).step.kkt; });
  real("objective", Kind::real, [&](std::size_t k) { return rec(k).step.objective; });
  real("qp_iterations", Kind::integer, [&](std::size_t k) { return rec(k).step.qp_iterations; });
  real("active_set_iterations", Kind::integer, [&](std::size_t k) { return rec(k).step.active_set_iterations; });
  real("fast_path", Kind::integer, [&](std::size_t k) { return rec(k).step.fast_path ? 1.0 : 0.0; });
  add("status", Kind::text, [&](std::size_t k, StepTable::Column& c) {
    c.texts.emplace_back(core::to_string(rec(k).step.status));
  });
  add("source", Kind::text, [&](std::size_t k, StepTable::Column& c) {
    c.texts.emplace_back(backends::rti::to_string(rec(k).step.source));
  });
  real("max_slack", Kind::real, [&](std::size_t k) { return rec(k).step.max_slack; });
  if (!r.online_ticks.empty()) {
    // reference online: the plan in use, its age, whether a re-plan ran, and what happened.
    // (The fillers run after this block: they capture r itself, nothing local to it.)
    const std::vector<OnlineTick>* ticks = &r.online_ticks;
    real("plan_id", Kind::integer, [ticks](std::size_t k) { return (*ticks)[k].plan; });
    real("plan_age_s", Kind::real, [ticks](std::size_t k) { return (*ticks)[k].plan_age_s; });
    real("replanning", Kind::integer, [ticks](std::size_t k) { return (*ticks)[k].in_flight ? 1.0 : 0.0; });
    add("planner_event", Kind::text,
        [ticks](std::size_t k, StepTable::Column& c) { c.texts.emplace_back((*ticks)[k].event); });
  }
  if (scenario.simulation.sensor) {
    // Per label (as e_<label>): the error of the state the controller got, and of the newest raw sample.
    for (const auto& [prefix, member] : {std::pair{"est_err_", &LoopRecord::estimate_errors},
                                         std::pair{"meas_err_", &LoopRecord::sample_errors}}) {
      for (const std::string& label : r.summary.error_labels) {
        optional(prefix + label, [&r, label, member](std::size_t k) -> std::optional<double> {
          const std::vector<std::string>& labels = r.record_labels[static_cast<std::size_t>(r.record_phase[k])];
          const auto it = std::find(labels.begin(), labels.end(), label);
          const Eigen::VectorXd& v = r.records[k].*member;
          if (it == labels.end() || v.size() == 0) return std::nullopt;
          return v[static_cast<Eigen::Index>(it - labels.begin())];
        });
      }
    }
  }
  for (std::size_t k = 0; k < table.rows; ++k) {
    for (const Filler& f : fillers) f.fill(k, table.columns[f.column]);
  }
  return table;
}

std::string steps_csv(const StepTable& table) {
  using Kind = StepTable::Kind;
  std::string out;
  for (std::size_t j = 0; j < table.columns.size(); ++j) out += (j ? "," : "") + table.columns[j].name;
  out += "\n";
  char buf[48];
  for (std::size_t k = 0; k < table.rows; ++k) {
    for (std::size_t j = 0; j < table.columns.size(); ++j) {
      const StepTable::Column& c = table.columns[j];
      if (j) out += ",";
      switch (c.kind) {
        case Kind::text: out += c.texts[k]; continue;
        case Kind::time: std::snprintf(buf, sizeof buf, "%.6f", c.values[k]); break;
        case Kind::integer: std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(c.values[k])); break;
        case Kind::optional_real:
          if (c.missing[k]) continue;
          std::snprintf(buf, sizeof buf, "%.10g", c.values[k]);
          break;
        case Kind::real: std::snprintf(buf, sizeof buf, "%.10g", c.values[k]); break;
      }
      out += buf;
    }
    out += "\n";
  }
  return out;
}

std::string steps_csv(const problems::Scenario& scenario, const ExperimentResult& r) {
  return steps_csv(steps_table(scenario, r));
}

std::string predictions_csv(const problems::Scenario& scenario, const ExperimentResult& r) {
  std::string out = "t,phase,controller,stage,t_stage,px,py,pz\n";
  char buf[160];
  for (std::size_t k = 0; k < r.records.size(); ++k) {
    const LoopRecord& rec = r.records[k];
    const std::string& name =
        r.phases[static_cast<std::size_t>(r.record_phase[k])].controllers[static_cast<std::size_t>(rec.controller)];
    for (Eigen::Index i = 0; i < rec.prediction.cols(); ++i) {
      std::snprintf(buf, sizeof buf, "%.6f,%d,%s,%ld,%.6f,%.9g,%.9g,%.9g\n", rec.t, r.record_phase[k], name.c_str(),
                    static_cast<long>(i), rec.t + static_cast<double>(i) * scenario.controller.ts, rec.prediction(0, i),
                    rec.prediction(1, i), rec.prediction(2, i));
      out += buf;
    }
  }
  return out;
}

/// How far the last record's position (group p) is from the goal's: the run's
/// settling against where it was to arrive (null without a position goal or records, or
/// with more than one phase).
nlohmann::json final_goal_distance(const problems::Scenario& scenario, const ExperimentResult& r) {
  if (r.records.empty() || r.phases.size() != 1) return nullptr;  // a later phase has its own goal
  for (const core::StateGroup& g : scenario.model.model->state_groups()) {
    if (g.name != "p" || g.kind != core::GroupKind::vector) continue;
    const Eigen::VectorXd& x = r.records.back().x;
    if (x.size() != scenario.model.model->nx()) return nullptr;  // a later phase's model
    double d2 = 0.0;
    for (int i = g.offset; i < g.offset + g.size; ++i) {
      if (!scenario.goal_mask[static_cast<std::size_t>(i)]) return nullptr;
      d2 += (x[i] - scenario.goal_state[i]) * (x[i] - scenario.goal_state[i]);
    }
    return number(std::sqrt(d2));
  }
  return nullptr;
}

/// simulation.sensor: the sensor and estimator, what they did, and the RMS and maximum
/// errors per label of the state the controllers got and of the newest raw samples.
nlohmann::json sensing_json(const problems::Scenario& scenario, const ExperimentResult& r) {
  const problems::SensorSettings& s = *scenario.simulation.sensor;
  const ExperimentSummary& sm = r.summary;
  nlohmann::json estimate = nlohmann::json::object(), sample = nlohmann::json::object();
  for (std::size_t i = 0; i < sm.error_labels.size() && i < sm.estimate_errors.size(); ++i) {
    estimate[sm.error_labels[i] + "_rms"] = number(sm.estimate_errors[i].rms);
    estimate[sm.error_labels[i] + "_max"] = number(sm.estimate_errors[i].max);
    sample[sm.error_labels[i] + "_rms"] = number(sm.sample_errors[i].rms);
    sample[sm.error_labels[i] + "_max"] = number(sm.sample_errors[i].max);
  }
  return {{"model", problems::sensor_model_table().name(s.model)},
          {"rate_hz", s.rate_hz},
          {"delay_s", s.delay_s},
          {"estimator", problems::estimator_table().name(s.estimator)},
          {"samples", r.sensing.samples},
          {"fused", r.sensing.fused},
          {"rejected", r.sensing.rejected},
          {"nonfinite_estimates", sm.nonfinite_estimates},
          {"estimate_error", estimate},
          {"sample_error", sample}};
}

/// reference online: the re-plans (each with its trigger, latency and outcome) and
/// their statistics; latency and plan age in seconds.
nlohmann::json online_json(const ExperimentResult& r) {
  nlohmann::json plans = nlohmann::json::array();
  std::vector<double> latency, age;
  int used = 0, failed = 0, late = 0;
  for (const OnlinePlanRecord& p : r.online_plans) {
    plans.push_back({{"id", p.id},
                     {"trigger", p.trigger},
                     {"t_start", p.t_start},
                     {"t_available", number(p.t_available)},
                     {"t_used", p.t_used < 0.0 ? nlohmann::json(nullptr) : nlohmann::json(p.t_used)},
                     {"latency_s", p.latency_s},
                     {"outcome", p.outcome},
                     {"status", p.status},
                     {"iterations", p.iterations},
                     {"cost", number(p.cost)},
                     {"c_max", number(p.c_max)},
                     {"knots", p.knots}});
    if (p.id > 0) latency.push_back(p.latency_s);
    used += p.outcome == "used" ? 1 : 0;
    failed += p.outcome == "failed" ? 1 : 0;
    late += p.outcome == "late" ? 1 : 0;
  }
  for (const OnlineTick& t : r.online_ticks) age.push_back(t.plan_age_s);
  return {{"plans", plans},
          {"replans", static_cast<int>(r.online_plans.size()) - 1},
          {"used", used},
          {"failed", failed},
          {"late", late},
          {"latency_s", stats_json(stats_of(latency))},
          {"plan_age_s", stats_json(stats_of(age))}};
}

nlohmann::json summary_json(const problems::Scenario& scenario, const ExperimentResult& r,
                            const nlohmann::json& plans) {
  const control::ExperimentSummary& s = r.summary;
  nlohmann::json j;
  j["status"] = std::string(core::to_string(r.status.code));
  j["message"] = r.status.message;
  j["scenario"] = scenario.name;
  j["scenario_file"] = scenario.file;
  j["steps"] = s.steps;
  j["simulated_s"] = number(r.records.empty() ? 0.0 : r.records.back().t + scenario.controller.ts);
  j["wall_time_s"] = r.wall_time_s;
  j["planning_time_s"] = r.planning_time_s;
  j["tracking"] = nlohmann::json::object();
  for (std::size_t i = 0; i < s.error_labels.size(); ++i) {
    j["tracking"][s.error_labels[i] + "_rms"] = number(s.errors[i].rms);
    j["tracking"][s.error_labels[i] + "_max"] = number(s.errors[i].max);
  }
  j["feedback_delay_s"] = stats_json(s.delay);
  j["feedback_time_s"] = stats_json(s.feedback);
  j["preparation_s"] = stats_json(s.preparation);
  j["min_obstacle_clearance_m"] = number(s.min_obstacle_clearance_m);
  j["energy"] = number(s.energy);
  j["energy_unit"] = "N^2 s";
  j["shaft_energy_J"] = number(s.shaft_energy_J);
  j["non_optimal_steps"] = s.non_optimal_steps;
  j["off_fast_path_steps"] = s.off_fast_path_steps;
  j["relaxed_steps"] = s.relaxed_steps;
  j["overruns"] = s.overruns;
  j["max_qp_iterations"] = s.max_qp_iterations;
  j["max_slack"] = number(s.max_slack);
  j["soft_active_steps"] = s.soft_active_steps;
  const sim::PlantCounters& pc = r.plant;
  j["plant"] = {{"advances", pc.advances},           {"restarts", pc.restarts},
                {"lag_switches", pc.lag_switches},   {"steps", pc.steps},
                {"rhs_evals", pc.rhs_evals},         {"jacobian_evals", pc.jacobian_evals},
                {"error_test_fails", pc.error_test_fails}, {"nonlinear_conv_fails", pc.nonlinear_conv_fails},
                {"failures", pc.failures}};
  j["online"] = r.online_plans.empty() ? nlohmann::json(nullptr) : online_json(r);
  if (scenario.simulation.sensor) j["sensing"] = sensing_json(scenario, r);
  j["final_goal_distance_m"] = final_goal_distance(scenario, r);
  j["step_response"] = scenario.simulation.reference == problems::Scenario::Simulation::Reference::setpoint
                           ? step_response_json(r)
                           : nlohmann::json(nullptr);
  nlohmann::json phases = nlohmann::json::array();
  for (const control::PhaseInfo& p : r.phases) {
    phases.push_back({{"scenario", p.scenario},
                      {"t_start", p.t_start},
                      {"t_end", p.t_end},
                      {"plan_status", p.plan_status},
                      {"controllers", p.controllers}});
  }
  j["phases"] = phases;
  if (r.grasp.t >= 0.0) {
    j["grasp"] = {{"t", r.grasp.t},
                  {"linear_momentum_before", vec3(r.grasp.linear_momentum_before)},
                  {"linear_momentum_after", vec3(r.grasp.linear_momentum_after)},
                  {"angular_momentum_before", vec3(r.grasp.angular_momentum_before)},
                  {"angular_momentum_after", vec3(r.grasp.angular_momentum_after)},
                  {"model_switches", r.grasp.model_switches}};
  } else {
    j["grasp"] = nullptr;
  }
  j["plans"] = plans;
  // What the report draws around the flight: obstacles, the corridor, the input bounds.
  nlohmann::json obstacles = nlohmann::json::array();
  for (const core::SphereObstacle& o : scenario.obstacles) {
    obstacles.push_back({{"center", vec3(o.center)}, {"radius", o.radius}, {"barrier_radius", o.barrier_radius()}});
  }
  // Input bounds in the family's report unit (rpm for the free-flyer), else in model units.
  const problems::ModelFamily& family = problems::model_family(scenario.model_family);
  const std::string unit = family.report_unit();
  const auto in_unit = [&](double f) {
    return std::isfinite(f) ? nlohmann::json(unit.empty() ? f : family.input_to_report_unit(f)) : nlohmann::json(nullptr);
  };
  nlohmann::json lower = nlohmann::json::array(), upper = nlohmann::json::array();
  for (const core::StateGroup& g : scenario.model.model->state_groups()) {
    if (g.name != "p" || scenario.bounds.state_lower.size() == 0) continue;
    for (int i = g.offset; i < g.offset + g.size; ++i) {
      lower.push_back(number(scenario.bounds.state_lower[i]));
      upper.push_back(number(scenario.bounds.state_upper[i]));
    }
  }
  const auto& cb = scenario.controller.bounds.input_lower.size() > 0 ? scenario.controller.bounds : scenario.bounds;
  const std::string suffix = unit.empty() ? "" : "_" + unit;
  j["scene"] = {{"obstacles", obstacles},
                {"position_lower", lower},
                {"position_upper", upper},
                {"input_unit", unit},
                {"plan_input" + suffix, {in_unit(scenario.bounds.input_lower.minCoeff()), in_unit(scenario.bounds.input_upper.maxCoeff())}},
                {"controller_input" + suffix, {in_unit(cb.input_lower.minCoeff()), in_unit(cb.input_upper.maxCoeff())}},
                {"ts", scenario.controller.ts},
                {"N", scenario.controller.N}};
  return j;
}

void clear_run_directory(const std::string& dir) {
  for (const char* f : {"steps.csv", "steps_partial.csv", "predictions.csv", "summary.json", "run.yaml"}) {
    std::filesystem::remove(dir + "/" + f);
  }
  // QP dumps of an earlier run (`--dump-qp`).
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.starts_with("qp_") && name.ends_with(".json")) std::filesystem::remove(entry.path(), ec);
  }
}

nlohmann::json write_run_directory(const std::string& dir, const problems::Scenario& scenario,
                                   const ExperimentResult& result, const nlohmann::json& plans) {
  const bool ok = result.status.ok();
  write_file_atomically(dir + (ok ? "/steps.csv" : "/steps_partial.csv"), steps_csv(scenario, result));
  if (ok) write_file_atomically(dir + "/predictions.csv", predictions_csv(scenario, result));
  nlohmann::json summary = summary_json(scenario, result, plans);
  write_file_atomically(dir + "/summary.json", summary.dump(2) + "\n");
  return summary;
}

}  // namespace ocplab::control
