// scenario_yaml(): the resolved scenario written back as a scenario file.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::problems {
namespace {

/// Round-trip exact numbers; infinities as YAML's .inf.
std::string number(double v) {
  if (std::isinf(v)) return v > 0 ? ".inf" : "-.inf";
  char buf[32];
  for (int digits = 15; digits <= 17; ++digits) {  // the shortest that reads back exactly
    std::snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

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
  e << YAML::Key << "model" << YAML::Value << YAML::Load(s.model_yaml);
  e << YAML::Key << "horizon" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "knots" << YAML::Value
    << s.knots << YAML::Key << "dt" << YAML::Value << number(s.dt) << YAML::EndMap;
  e << YAML::Key << "initial" << YAML::Value;
  emit_state(e, model, s.initial_state, nullptr);
  if (std::find(s.goal_mask.begin(), s.goal_mask.end(), true) != s.goal_mask.end()) {
    e << YAML::Key << "goal" << YAML::Value;
    emit_state(e, model, s.goal_state, &s.goal_mask);
  }
  e << YAML::Key << "cost" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "type" << YAML::Value << (s.cost.type == ScenarioCost::Type::nmpc ? "nmpc" : "lqr_tracking");
  e << YAML::Key << "attitude" << YAML::Value << (s.cost.attitude == core::AttitudeResidual::raw ? "raw" : "dtheta");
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
      e << YAML::Flow << YAML::BeginMap << YAML::Key << "center" << YAML::Value;
      emit_vector(e, o.center.head(dim));
      e << YAML::Key << "radius" << YAML::Value << number(o.radius) << YAML::Key << "margin" << YAML::Value
        << number(o.margin) << YAML::Key << "clearance" << YAML::Value << number(o.clearance) << YAML::EndMap;
    }
    e << YAML::EndSeq;
  }
  const Scenario::Controller& c = s.controller;
  e << YAML::Key << "controller" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "N" << YAML::Value << c.N << YAML::Key << "ts" << YAML::Value << number(c.ts);
  e << YAML::Key << "W_p" << YAML::Value << number(c.W_p) << YAML::Key << "W_theta" << YAML::Value
    << number(c.W_theta) << YAML::Key << "W_u" << YAML::Value << number(c.W_u) << YAML::Key << "W_pN"
    << YAML::Value << number(c.W_pN) << YAML::Key << "W_thetaN" << YAML::Value << number(c.W_thetaN);
  e << YAML::Key << "bounds" << YAML::Value;
  emit_bounds(e, model, c.bounds.state_lower.size() == model.nx() ? c.bounds : s.bounds);
  e << YAML::Key << "obstacles" << YAML::Value << c.obstacles << YAML::Key << "obstacle_backoff" << YAML::Value
    << number(c.obstacle_backoff);
  e << YAML::Key << "qp_solver" << YAML::Value << c.qp_solver << YAML::Key << "scheme" << YAML::Value << c.scheme
    << YAML::Key << "formation" << YAML::Value
    << c.formation << YAML::Key << "deadline_s" << YAML::Value << number(c.deadline_s);
  e << YAML::EndMap;
  e << YAML::Key << "planner" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "backend" << YAML::Value << s.planner.backend << YAML::Key << "transcription" << YAML::Value
    << s.planner.transcription;
  if (!s.planner.options.empty()) {
    e << YAML::Key << "options" << YAML::Value << YAML::BeginMap;
    for (const auto& [k, v] : s.planner.options) e << YAML::Key << k << YAML::Value << v;
    e << YAML::EndMap;
  }
  e << YAML::EndMap;
  const Scenario::Simulation& m = s.simulation;
  using R = Scenario::Simulation::Reference;
  using D = Scenario::Simulation::Delay;
  e << YAML::Key << "simulation" << YAML::Value << YAML::BeginMap;
  e << YAML::Key << "duration" << YAML::Value << number(m.duration);
  e << YAML::Key << "reference" << YAML::Value << (m.reference == R::plan ? "plan" : "setpoint");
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
  e << YAML::Key << "delay" << YAML::Value
    << (m.delay == D::measured ? "measured" : m.delay == D::constant ? "constant" : "zero");
  if (m.delay == D::constant) e << YAML::Key << "delay_s" << YAML::Value << number(m.delay_s);
  e << YAML::Key << "noise" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "p" << YAML::Value
    << number(m.noise_p) << YAML::Key << "v" << YAML::Value << number(m.noise_v) << YAML::Key << "theta"
    << YAML::Value << number(m.noise_theta) << YAML::Key << "w" << YAML::Value << number(m.noise_w) << YAML::EndMap;
  e << YAML::Key << "seed" << YAML::Value << m.seed;
  e << YAML::Key << "plant" << YAML::Value << YAML::Flow << YAML::BeginMap;
  if (!m.plant_configuration.empty()) e << YAML::Key << "configuration" << YAML::Value << m.plant_configuration;
  e << YAML::Key << "drag" << YAML::Value << m.drag << YAML::Key << "motor_lag" << YAML::Value << m.motor_lag
    << YAML::EndMap;
  if (!m.then.empty()) {
    e << YAML::Key << "then" << YAML::Value << m.then;
    e << YAML::Key << "grasp" << YAML::Value << YAML::Flow << YAML::BeginMap << YAML::Key << "tolerance_p"
      << YAML::Value << number(m.grasp_tolerance_p) << YAML::Key << "tolerance_v" << YAML::Value
      << number(m.grasp_tolerance_v) << YAML::Key << "timeout" << YAML::Value << number(m.grasp_timeout)
      << YAML::EndMap;
  }
  e << YAML::EndMap;
  e << YAML::EndMap;
  if (!e.good()) throw core::ValidationError("scenario", std::string("YAML emitter: ") + e.GetLastError());
  return std::string(e.c_str()) + "\n";
}

}  // namespace ocplab::problems
