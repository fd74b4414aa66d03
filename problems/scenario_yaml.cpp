// scenario_yaml(): the resolved scenario written back as a scenario file.
#include <yaml-cpp/yaml.h>

#include <algorithm>

#include "core/option_table.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::problems {
namespace {

std::string number(double v) { return core::format_real(v); }

void emit_vector(YAML::Emitter& e, const Eigen::Ref<const Eigen::VectorXd>& v) {
  e << YAML::Flow << YAML::BeginSeq;
  for (Eigen::Index i = 0; i < v.size(); ++i) e << number(v[i]);
  e << YAML::EndSeq;
}

/// The groups of x (only those with mask set, when given).
void emit_state(YAML::Emitter& e, const core::Model& model, const Eigen::VectorXd& x, const std::vector<bool>* mask) {
  e << YAML::Flow << YAML::BeginMap;
  for (const core::StateGroup& g : model.state_groups()) {
    if (mask && !(*mask)[static_cast<std::size_t>(g.offset)]) continue;
    e << YAML::Key << g.name << YAML::Value;
    emit_vector(e, x.segment(g.offset, g.size));
  }
  e << YAML::EndMap;
}

void emit_weights(YAML::Emitter& e, const std::vector<core::ResidualSegment>& segments) {
  e << YAML::Flow << YAML::BeginMap;
  for (const core::ResidualSegment& s : segments) e << YAML::Key << s.group << YAML::Value << number(s.weight);
  e << YAML::EndMap;
}

void emit_bounds(YAML::Emitter& e, const core::Model& model, const ScenarioBounds& b) {
  e << YAML::BeginMap;
  for (const core::StateGroup& g : model.state_groups()) {
    const Eigen::VectorXd lo = b.state_lower.segment(g.offset, g.size), hi = b.state_upper.segment(g.offset, g.size);
    if (lo.array().isInf().all() && hi.array().isInf().all()) continue;
    e << YAML::Key << g.name << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "lower" << YAML::Value;
    emit_vector(e, lo);
    e << YAML::Key << "upper" << YAML::Value;
    emit_vector(e, hi);
    e << YAML::EndMap;
  }
  if (!(b.input_lower.array().isInf().all() && b.input_upper.array().isInf().all())) {
    e << YAML::Key << "u" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "lower" << YAML::Value;
    emit_vector(e, b.input_lower);
    e << YAML::Key << "upper" << YAML::Value;
    emit_vector(e, b.input_upper);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
}

/// The rows of a table as a map (rows whose text is empty, such as an unset plant
/// configuration, are left out: absent reads back as that default).
template <class S>
void emit_table(YAML::Emitter& e, const core::OptionTable<S>& table, const S& s, bool flow = false) {
  if (flow) e << YAML::Flow;
  e << YAML::BeginMap;
  for (const auto& row : table.rows()) {
    const std::string text = row.text(s);
    if (!text.empty()) e << YAML::Key << row.key << YAML::Value << text;
  }
}

/// A section's solver options map (nothing when empty).
void emit_options(YAML::Emitter& e, const std::vector<std::pair<std::string, std::string>>& options) {
  if (options.empty()) return;
  e << YAML::Key << "options" << YAML::Value << YAML::BeginMap;
  for (const auto& [k, v] : options) e << YAML::Key << k << YAML::Value << v;
  e << YAML::EndMap;
}

/// controller.soft or planner.soft inside its section's map (nothing when both are hard).
void emit_soft(YAML::Emitter& e, const std::optional<core::SoftPenalty>& obstacles,
               const std::optional<core::SoftPenalty>& state_bounds) {
  if (!obstacles && !state_bounds) return;
  e << YAML::Key << "soft" << YAML::Value << YAML::BeginMap;
  for (const auto& [key, p] : {std::pair{"obstacles", &obstacles}, std::pair{"state_bounds", &state_bounds}}) {
    if (!*p) continue;
    e << YAML::Key << key << YAML::Value;
    emit_table(e, soft_setting_table(), SoftSetting{(*p)->l1, (*p)->l2}, true);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
}

/// model, horizon, initial, goal, cost, bounds, obstacles and planner: what the plan depends on.
void emit_planning_sections(YAML::Emitter& e, const Scenario& s) {
  const core::Model& model = *s.model.model;
  if (!s.model_yaml.empty()) e << YAML::Key << "model" << YAML::Value << YAML::Load(s.model_yaml);
  e << YAML::Key << "horizon" << YAML::Value;
  emit_table(e, horizon_table(), s, true);
  if (s.free_time) {
    e << YAML::Key << "free_time" << YAML::Value;
    emit_table(e, free_time_table(), *s.free_time, true);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  e << YAML::Key << "initial" << YAML::Value;
  emit_state(e, model, s.initial_state, nullptr);
  if (std::find(s.goal_mask.begin(), s.goal_mask.end(), true) != s.goal_mask.end()) {
    e << YAML::Key << "goal" << YAML::Value;
    emit_state(e, model, s.goal_state, &s.goal_mask);
  }
  e << YAML::Key << "cost" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << cost_type_table().name(s.cost.type);
  e << YAML::Key << "attitude" << YAML::Value << attitude_residual_table().name(s.cost.attitude);
  e << YAML::Key << "weights" << YAML::Value;
  emit_weights(e, s.cost.stage);
  e << YAML::Key << "terminal_weights" << YAML::Value;
  emit_weights(e, s.cost.terminal);
  e << YAML::Key << "reference" << YAML::Value;
  emit_state(e, model, s.cost.reference, nullptr);
  e << YAML::EndMap;
  e << YAML::Key << "bounds" << YAML::Value;
  emit_bounds(e, model, s.bounds);
  if (!s.obstacles.empty()) {
    const int dim = [&] {
      for (const core::StateGroup& g : model.state_groups())
        if (g.name == "p") return g.size;
      return 3;
    }();
    e << YAML::Key << "obstacles" << YAML::Value << YAML::BeginSeq;
    for (const core::SphereObstacle& o : s.obstacles) {
      e << YAML::Flow << YAML::BeginMap;
      if (o.path.empty()) {
        e << YAML::Key << "center" << YAML::Value;
        emit_vector(e, o.center.head(dim));
      } else {
        e << YAML::Key << "path" << YAML::Value << YAML::BeginSeq;
        for (const core::ObstacleWaypoint& w : o.path) {
          e << YAML::BeginMap << YAML::Key << "t" << YAML::Value << number(w.t) << YAML::Key << "center" << YAML::Value;
          emit_vector(e, w.center.head(dim));
          e << YAML::EndMap;
        }
        e << YAML::EndSeq;
      }
      e << YAML::Key << "radius" << YAML::Value << number(o.radius) << YAML::Key << "margin" << YAML::Value
        << number(o.margin) << YAML::Key << "clearance" << YAML::Value << number(o.clearance);
      if (o.velocity.squaredNorm() > 0.0) {
        e << YAML::Key << "velocity" << YAML::Value;
        emit_vector(e, o.velocity.head(dim));
      }
      if (std::isfinite(o.from)) e << YAML::Key << "from" << YAML::Value << number(o.from);
      if (std::isfinite(o.until)) e << YAML::Key << "until" << YAML::Value << number(o.until);
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  e << YAML::Key << "planner" << YAML::Value;
  emit_table(e, planner_table(), s.planner);
  emit_options(e, s.planner.options);
  emit_soft(e, s.planner.soft_obstacles, s.planner.soft_state_bounds);
  e << YAML::EndMap;
}

std::string finish(const YAML::Emitter& e) {
  if (!e.good()) throw core::ValidationError("scenario", std::string("YAML emitter: ") + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

}  // namespace

std::string scenario_yaml(const Scenario& s) {
  if (s.model_yaml.empty() || !s.model.model) {
    throw core::ValidationError("model", "the scenario has no model section to write (built in code)");
  }
  const core::Model& model = *s.model.model;
  YAML::Emitter e;
  e << YAML::BeginMap;
  e << YAML::Key << "name" << YAML::Value << s.name;
  e << YAML::Key << "description" << YAML::Value << s.description;
  emit_planning_sections(e, s);
  const Scenario::Controller& c = s.controller;
  e << YAML::Key << "controller" << YAML::Value;
  emit_table(e, controller_table(), c);
  e << YAML::Key << "bounds" << YAML::Value;
  emit_bounds(e, model, c.bounds.state_lower.size() == model.nx() ? c.bounds : s.bounds);
  emit_soft(e, c.soft_obstacles, c.soft_state_bounds);
  emit_options(e, c.options);
  for (const auto& [key, table] : {std::pair{"pid", &pid_table()}, std::pair{"geometric", &geometric_table()},
                                   std::pair{"lqr", &lqr_table()}}) {
    e << YAML::Key << key << YAML::Value;
    emit_table(e, *table, c.baseline, true);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  const Scenario::Simulation& m = s.simulation;
  e << YAML::Key << "simulation" << YAML::Value;
  emit_table(e, simulation_table(), m);
  if (!m.waypoints.empty()) {
    e << YAML::Key << "waypoints" << YAML::Value << YAML::BeginSeq;
    for (const auto& w : m.waypoints) {
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "t" << YAML::Value << number(w.t);
      for (const core::StateGroup& g : model.state_groups()) {
        e << YAML::Key << g.name << YAML::Value;
        emit_vector(e, w.state.segment(g.offset, g.size));
      }
      e << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  if (m.reference == Scenario::Simulation::Reference::online) {
    e << YAML::Key << "online" << YAML::Value;
    emit_table(e, online_table(), m.online, true);
    e << YAML::EndMap;
  }
  if (m.sensor) {
    e << YAML::Key << "sensor" << YAML::Value;
    emit_table(e, sensor_table(), *m.sensor, true);
    e << YAML::EndMap;
  } else {
    e << YAML::Key << "noise" << YAML::Value;
    emit_table(e, noise_table(), m, true);
    e << YAML::EndMap;
  }
  e << YAML::Key << "plant" << YAML::Value;
  emit_table(e, plant_table(), m, true);
  e << YAML::EndMap;
  if (!m.then.empty()) {
    e << YAML::Key << "then" << YAML::Value << m.then;
    e << YAML::Key << "grasp" << YAML::Value;
    emit_table(e, grasp_table(), m, true);
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  e << YAML::EndMap;
  return finish(e);
}

std::string planning_yaml(const Scenario& s) {
  if (!s.model.model) throw core::ValidationError("model", "the scenario has no model");
  YAML::Emitter e;
  e << YAML::BeginMap;
  // The model as resolved too: a family default that changes changes the plan.
  e << YAML::Key << "model_family" << YAML::Value << s.model_family;
  e << YAML::Key << "model_properties" << YAML::Value << s.model.properties.dump();
  e << YAML::Key << "model_parameters" << YAML::Value << YAML::Flow << YAML::BeginSeq;
  for (double p : s.model.parameters) e << number(p);
  e << YAML::EndSeq;
  e << YAML::Key << "clearance_radius" << YAML::Value << number(s.model.clearance_radius);
  emit_planning_sections(e, s);
  e << YAML::EndMap;
  return finish(e);
}

}  // namespace ocplab::problems
