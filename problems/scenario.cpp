#include "problems/scenario.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>

#include "core/time_scaling.hpp"
#include "core/validation.hpp"
#include "problems/data_directory.hpp"

namespace ocplab::problems {
namespace {

using io::YamlReader;
namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kUnitTolerance = 1e-9;

const std::vector<std::string> kTopLevelKeys = {"name", "description", "model",     "horizon",    "initial", "goal",
                                                "cost", "bounds",      "obstacles", "controller", "planner",
                                                "simulation"};

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& s : items) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string stem_of(const std::string& path) {
  std::string stem = fs::path(path).filename().string();
  const auto dot = stem.rfind('.');
  return dot == std::string::npos || dot == 0 ? stem : stem.substr(0, dot);
}

/// Rejects keys of a map section that are not in `known` before anything is read, so
/// that a misspelt key is reported as unknown rather than a required one as missing.
void require_known_keys(const YamlReader& section, const std::vector<std::string>& known) {
  if (!section.is_map()) section.fail("must be a map");
  for (const std::string& key : known) (void)section.optional(key);
  section.reject_unknown_keys();
}

double finite(const YamlReader& r) {
  const double v = r.as_double();
  if (!std::isfinite(v)) r.fail("must be finite (got " + core::format_number(v) + ")");
  return v;
}

double positive(const YamlReader& r) {
  const double v = finite(r);
  if (!(v > 0.0)) r.fail("must be positive (got " + core::format_number(v) + ")");
  return v;
}

double nonnegative(const YamlReader& r) {
  const double v = finite(r);
  if (!(v >= 0.0)) r.fail("must be non-negative (got " + core::format_number(v) + ")");
  return v;
}

double optional_value(const YamlReader& parent, const std::string& key, double fallback,
                      double (*check)(const YamlReader&)) {
  const auto c = parent.optional(key);
  return c ? check(*c) : fallback;
}

std::vector<std::string> group_names(const core::Model& model) {
  std::vector<std::string> names;
  for (const core::StateGroup& g : model.state_groups()) names.push_back(g.name);
  return names;
}

std::optional<core::StateGroup> find_group(const core::Model& model, const std::string& name) {
  for (const core::StateGroup& g : model.state_groups()) {
    if (g.name == name) return g;
  }
  return std::nullopt;
}

core::StateGroup require_group(const core::Model& model, const YamlReader& r, const std::string& name,
                               bool input_allowed) {
  if (const auto g = find_group(model, name)) return *g;
  r.fail("unknown state group '" + name + "' (model " + model.name() + " has " + join(group_names(model)) +
         (input_allowed ? ", and u for the inputs)" : ")"));
}

Eigen::VectorXd default_state(const core::Model& model) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(model.nx());
  for (int o : model.quaternion_offsets()) x[o] = 1.0;
  return x;
}

/// A group's value: a list of its size (a scalar also for size-1 groups), finite,
/// unit norm for quaternions.
Eigen::VectorXd read_group_value(const YamlReader& r, const core::StateGroup& g) {
  Eigen::VectorXd v = g.size == 1 && r.is_scalar() ? Eigen::VectorXd::Constant(1, r.as_double()) : r.as_vector(g.size);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) r.fail("must be finite (got " + core::format_number(v[i]) + ")");
  }
  if (g.kind == core::GroupKind::quaternion && std::abs(v.norm() - 1.0) > kUnitTolerance) {
    r.fail("must be a unit quaternion [w, x, y, z] (norm " + core::format_number(v.norm()) + ")");
  }
  return v;
}

/// A map of state groups to values: writes each group's slice of x (and sets mask there)
/// and records the groups' locations.
void read_state_map(const YamlReader& section, const core::Model& model, Eigen::VectorXd& x, std::vector<bool>* mask,
                    Scenario& s) {
  if (!section.is_map()) section.fail("must be a map of state groups (" + join(group_names(model)) + ")");
  for (const std::string& key : section.keys()) {
    const YamlReader r = section[key];
    const core::StateGroup g = require_group(model, r, key, false);
    x.segment(g.offset, g.size) = read_group_value(r, g);
    if (mask) std::fill_n(mask->begin() + g.offset, g.size, true);
    s.locations[r.path()] = r.where();
  }
  section.reject_unknown_keys();
}

/// Segments of a weights map; "u" is the input where allowed.
std::vector<core::ResidualSegment> read_weights(const YamlReader& section, const core::Model& model,
                                                core::AttitudeResidual attitude, bool input_allowed) {
  if (!section.is_map()) section.fail("must be a map of state groups" + std::string(input_allowed ? " and u" : ""));
  std::vector<core::ResidualSegment> segments;
  for (const std::string& key : section.keys()) {
    const YamlReader r = section[key];
    if (key == "u" && !input_allowed) r.fail("the terminal stage has no input");
    if (key != "u") require_group(model, r, key, input_allowed);
    segments.push_back({key, nonnegative(r), attitude});
  }
  section.reject_unknown_keys();
  return segments;
}

void read_cost(const YamlReader& c, Scenario& s) {
  require_known_keys(c, {"type", "attitude", "weights", "terminal_factor", "terminal_weights", "reference"});
  const core::Model& model = *s.model.model;
  ScenarioCost& cost = s.cost;
  if (const auto t = c.optional("type")) cost.type = cost_type_table().parse(t->where(), t->as_string());
  const bool lqr = cost.type == ScenarioCost::Type::lqr_tracking;
  cost.attitude = lqr ? core::AttitudeResidual::raw : core::AttitudeResidual::dtheta;
  if (const auto a = c.optional("attitude")) cost.attitude = attitude_residual_table().parse(a->where(), a->as_string());
  cost.stage = read_weights(c["weights"], model, cost.attitude, true);
  const auto factor = c.optional("terminal_factor");
  if (const auto tw = c.optional("terminal_weights")) {
    if (factor) tw->fail("cannot be combined with cost.terminal_factor");
    cost.terminal = read_weights(*tw, model, cost.attitude, false);
  } else {
    const double f = factor ? nonnegative(*factor) : (lqr ? 10.0 : 1.0);
    for (const core::ResidualSegment& seg : cost.stage) {
      if (seg.group != "u") cost.terminal.push_back({seg.group, f * seg.weight, seg.attitude});
    }
  }
  cost.reference = default_state(model);
  for (int i = 0; i < model.nx(); ++i) {
    if (s.goal_mask[static_cast<std::size_t>(i)]) cost.reference[i] = s.goal_state[i];
  }
  if (const auto r = c.optional("reference")) read_state_map(*r, model, cost.reference, nullptr, s);
}

/// lower/upper of a bounds map: absent = infinite, a scalar for every component, or a list of n.
Eigen::VectorXd read_bound_side(const YamlReader& r, const std::string& key, int n, double fallback) {
  const auto c = r.optional(key);
  if (!c) return Eigen::VectorXd::Constant(n, fallback);
  return c->is_scalar() ? Eigen::VectorXd::Constant(n, c->as_double()) : c->as_vector(n);
}

ScenarioBounds unbounded(const core::Model& model) {
  ScenarioBounds b;
  b.state_lower = Eigen::VectorXd::Constant(model.nx(), -kInf);
  b.state_upper = Eigen::VectorXd::Constant(model.nx(), kInf);
  b.input_lower = Eigen::VectorXd::Constant(model.nu(), -kInf);
  b.input_upper = Eigen::VectorXd::Constant(model.nu(), kInf);
  return b;
}

void read_bounds(const YamlReader& b, Scenario& s, const ModelFamily& family, ScenarioBounds& bounds) {
  const core::Model& model = *s.model.model;
  if (!b.is_map()) b.fail("must be a map of state groups and u");
  const std::vector<std::string> state_names = model.state_names();
  const std::vector<std::string> input_names = model.input_names();
  for (const std::string& key : b.keys()) {
    const YamlReader r = b[key];
    const bool input = key == "u";
    const core::StateGroup g = input ? core::StateGroup{"u", 0, model.nu()} : require_group(model, r, key, true);
    const int offset = g.offset;
    const int n = g.size;
    Eigen::VectorXd lo, hi;
    std::optional<YamlReader> unit;
    if (r.is_sequence()) {
      const Eigen::VectorXd pair = r.as_vector(2);
      lo = Eigen::VectorXd::Constant(n, pair[0]);
      hi = Eigen::VectorXd::Constant(n, pair[1]);
    } else if (r.is_map()) {
      require_known_keys(
          r, input ? std::vector<std::string>{"lower", "upper", "unit"} : std::vector<std::string>{"lower", "upper"});
      lo = read_bound_side(r, "lower", n, -kInf);
      hi = read_bound_side(r, "upper", n, kInf);
      if (input) unit = r.optional("unit");
    } else {
      r.fail("must be [lower, upper] or a map with lower and upper");
    }
    for (int i = 0; i < n; ++i) {
      if (lo[i] > hi[i]) {
        const std::string& name =
            input ? input_names[static_cast<std::size_t>(i)] : state_names[static_cast<std::size_t>(offset + i)];
        r.fail("lower bound " + core::format_number(lo[i]) + " exceeds upper bound " + core::format_number(hi[i]) +
               " for component " + name);
      }
    }
    if (unit) {
      const std::string u = unit->as_string();
      for (int i = 0; i < n; ++i) {
        lo[i] = family.input_from_unit(lo[i], u, *unit);
        hi[i] = family.input_from_unit(hi[i], u, *unit);
      }
    }
    (input ? bounds.input_lower : bounds.state_lower).segment(offset, n) = lo;
    (input ? bounds.input_upper : bounds.state_upper).segment(offset, n) = hi;
    bounds.groups.push_back(key);
    s.locations[r.path()] = r.where();
  }
  b.reject_unknown_keys();
}

/// Obstacles constrain state group "p" (2-D or 3-D); centers have its size.
void read_obstacles(const YamlReader& o, Scenario& s) {
  if (!o.is_sequence()) o.fail("must be a list of obstacles");
  const auto p = find_group(*s.model.model, "p");
  if (!p || p->kind != core::GroupKind::vector || p->size < 2 || p->size > 3) {
    o.fail("model " + s.model.model->name() + " has no 2-D or 3-D position group 'p' for obstacles");
  }
  const int dim = p->size;
  for (std::size_t i = 0; i < o.size(); ++i) {
    const YamlReader r = o[i];
    if (!r.is_map()) r.fail("must be a map with center and radius");
    require_known_keys(r, {"center", "radius", "margin", "clearance", "velocity", "path", "from", "until"});
    core::SphereObstacle ob;
    const auto point = [&](const YamlReader& v) {
      const Eigen::VectorXd c = v.as_vector(dim);
      if (!c.allFinite()) v.fail("must be finite");
      Eigen::Vector3d out = Eigen::Vector3d::Zero();
      for (int k = 0; k < dim; ++k) out[k] = c[k];  // (by coefficient: GCC 12's -Warray-bounds under AVX)
      return out;
    };
    const auto path = r.optional("path");
    if (path) {
      // Waypoints {t, center}: the center linear in time between them, held outside.
      if (!path->is_sequence() || path->size() == 0) path->fail("must be a non-empty list of {t, center}");
      if (r.has("center")) r["center"].fail("an obstacle with a path starts at its path's first center");
      if (r.has("velocity")) r["velocity"].fail("an obstacle with a path moves along it (velocity or path, not both)");
      for (std::size_t k = 0; k < path->size(); ++k) {
        const YamlReader w = (*path)[k];
        require_known_keys(w, {"t", "center"});
        core::ObstacleWaypoint wp;
        wp.t = finite(w["t"]);
        if (k > 0 && !(wp.t > ob.path.back().t)) w["t"].fail("must be later than the previous waypoint's");
        wp.center = point(w["center"]);
        ob.path.push_back(wp);
      }
      ob.center = ob.path.front().center;
    } else {
      ob.center = point(r["center"]);
      if (const auto v = r.optional("velocity")) ob.velocity = point(*v);
    }
    ob.radius = positive(r["radius"]);
    ob.margin = optional_value(r, "margin", 0.5, nonnegative);
    ob.clearance = optional_value(r, "clearance", s.model.clearance_radius, nonnegative);
    if (const auto f = r.optional("from")) ob.from = finite(*f);
    if (const auto u = r.optional("until")) {
      ob.until = finite(*u);
      if (!(ob.until > ob.from)) u->fail("must be later than from");
    }
    if (ob.time_varying() && ob.active_at(0.0)) {
      // A moving obstacle on top of the start is a scenario error, soft or not.
      Eigen::Vector3d p0 = Eigen::Vector3d::Zero();
      for (int k = 0; k < dim; ++k) p0[k] = s.initial_state[p->offset + k];
      const double d = (p0 - ob.center_at(0.0)).norm() - ob.barrier_radius();
      if (d < 0.0) {
        r.fail("the moving obstacle starts with the initial position inside its safety barrier (" +
               core::format_number(-d) + " m deep)");
      }
    }
    s.obstacles.push_back(ob);
    s.locations[r.path()] = r.where();
  }
}

/// controller.soft or planner.soft: {obstacles, state_bounds: {l1, l2}} ({} for the defaults).
void read_soft(const YamlReader& soft, std::optional<core::SoftPenalty>& obstacles,
               std::optional<core::SoftPenalty>& state_bounds) {
  if (!soft.is_map()) soft.fail("must be a map of constraint families (obstacles, state_bounds)");
  for (const std::string& key : soft.keys()) {
    const YamlReader family = soft[key];
    std::optional<core::SoftPenalty>* target = key == "obstacles"      ? &obstacles
                                               : key == "state_bounds" ? &state_bounds
                                                                       : nullptr;
    if (target == nullptr) family.fail("unknown constraint family (expected obstacles or state_bounds)");
    SoftSetting setting;
    io::read_table(family, soft_setting_table(), setting);  // {} for the defaults
    *target = core::SoftPenalty{setting.l1, setting.l2};
  }
  soft.reject_unknown_keys();
}

/// A map of solver option names to scalar values, kept as text (the solver parses them).
void read_option_map(const YamlReader& o, std::vector<std::pair<std::string, std::string>>& out) {
  if (!o.is_map()) o.fail("must be a map of solver option names to values");
  for (const std::string& key : o.keys()) {
    const YamlReader v = o[key];
    if (!v.is_scalar()) v.fail("must be a single value (the solver parses it)");
    out.emplace_back(key, v.as_string());
  }
}

void read_controller(const YamlReader& c, Scenario& s, const ModelFamily& family) {
  Scenario::Controller& ctl = s.controller;
  io::read_table(c, controller_table(), ctl, {"bounds", "soft", "options", "pid", "geometric", "lqr"});
  if (const auto g = c.optional("pid")) io::read_table(*g, pid_table(), ctl.baseline);
  if (const auto g = c.optional("geometric")) io::read_table(*g, geometric_table(), ctl.baseline);
  if (const auto g = c.optional("lqr")) io::read_table(*g, lqr_table(), ctl.baseline);
  if (const auto o = c.optional("options")) {
    read_option_map(*o, ctl.options);
    for (const auto& [key, value] : ctl.options) {
      if (key == "qp_solver") (*o)[key].fail("is controller.qp_solver");
      if (key == "feedback_deadline_s") (*o)[key].fail("is controller.deadline_s");
    }
  }
  if (const auto soft = c.optional("soft")) read_soft(*soft, ctl.soft_obstacles, ctl.soft_state_bounds);
  if (const auto b = c.optional("bounds")) {
    ctl.bounds = unbounded(*s.model.model);
    s.locations["controller.bounds"] = b->where();
    read_bounds(*b, s, family, ctl.bounds);
  }
  // The terminal weights default to the stage weights.
  if (!c.has("W_pN")) ctl.W_pN = ctl.W_p;
  if (!c.has("W_thetaN")) ctl.W_thetaN = ctl.W_theta;
  if (const auto d = c.optional("deadline_s"); d && !(ctl.deadline_s < ctl.ts)) d->fail("must be shorter than controller.ts");
  if (const auto m = c.optional("scheme"); m && ctl.scheme == "sqp" && ctl.deadline_s > 0.0) {
    m->fail("sqp has no deadline (controller.deadline_s): use rti or an NLP backend");
  }
  // The baselines solve no OCP: they ignore the NMPC's weights, obstacles and soft constraints.
  const bool baseline = ctl.scheme == "pid" || ctl.scheme == "geometric" || ctl.scheme == "lqr";
  if (const auto m = c.optional("scheme"); m && baseline && s.model_family != "freeflyer") {
    m->fail("the baseline controller " + ctl.scheme + " flies the free-flyer family only (this model is " +
            s.model_family + ")");
  }
  if (const auto soft = c.optional("soft"); soft && ctl.scheme != "rti" && ctl.scheme != "sqp" && !baseline) {
    soft->fail("soft constraints are priced by the rti and sqp schemes only (controller.scheme is " + ctl.scheme + ")");
  }
}

void read_planner(const YamlReader& p, Scenario::Planner& planner) {
  io::read_table(p, planner_table(), planner, {"options", "soft"});
  if (const auto soft = p.optional("soft")) read_soft(*soft, planner.soft_obstacles, planner.soft_state_bounds);
  // SLSQP is dense: its default is the condensed NLP over the inputs.
  if (!p.has("transcription")) {
    planner.transcription = planner.backend == "nlopt-slsqp" ? "single_shooting" : "multiple_shooting";
  }
  if (const auto o = p.optional("options")) read_option_map(*o, planner.options);
}

void read_simulation(const YamlReader& r, Scenario& s) {
  Scenario::Simulation& sim = s.simulation;
  io::read_table(r, simulation_table(), sim, {"waypoints", "noise", "sensor", "plant", "then", "grasp", "online"});
  const core::Model& model = *s.model.model;
  s.locations["simulation"] = r.where();
  if (const auto w = r.optional("waypoints")) {
    if (sim.reference != Scenario::Simulation::Reference::setpoint) {
      w->fail("waypoints need simulation.reference: setpoint");
    }
    if (!w->is_sequence() || w->size() == 0) w->fail("must be a non-empty list of {t, <state groups>}");
    Eigen::VectorXd previous = s.initial_state;
    double last_t = -kInf;
    for (std::size_t i = 0; i < w->size(); ++i) {
      const YamlReader wp = (*w)[i];
      if (!wp.is_map()) wp.fail("must be a map with t and state groups");
      Scenario::Simulation::Waypoint point;
      point.t = nonnegative(wp["t"]);
      if (!(point.t > last_t)) wp["t"].fail("waypoint times must increase");
      last_t = point.t;
      point.state = previous;
      for (const std::string& key : wp.keys()) {
        if (key == "t") continue;
        const YamlReader v = wp[key];
        const core::StateGroup g = require_group(model, v, key, false);
        point.state.segment(g.offset, g.size) = read_group_value(v, g);
      }
      wp.reject_unknown_keys();
      previous = point.state;
      sim.waypoints.push_back(std::move(point));
    }
  }
  if (const auto ds = r.optional("delay_s")) {
    if (sim.delay != Scenario::Simulation::Delay::constant) ds->fail("only with simulation.delay: constant");
    if (!(sim.delay_s < s.controller.ts)) {
      ds->fail("must be shorter than controller.ts (" + core::format_number(s.controller.ts) + " s)");
    }
  } else if (sim.delay == Scenario::Simulation::Delay::constant) {
    r.fail("simulation.delay: constant needs delay_s");
  }
  if (const auto n = r.optional("noise")) io::read_table(*n, noise_table(), sim);
  if (const auto n = r.optional("sensor")) {
    if (r.has("noise")) n->fail("conflicts with simulation.noise (the sensor's noise_* replace it: give one of the two)");
    if (!n->is_map()) n->fail("must be a map");
    SensorSettings sensor;
    if (const auto m = n->optional("model")) {
      if (!m->is_scalar()) m->fail("must be a single value");
      if (sensor_model_table().parse(m->where(), m->as_string()) == SensorSettings::Model::odometry) {
        sensor = odometry_preset();
      }
    }
    io::read_table(*n, sensor_table(), sensor);
    sim.sensor = sensor;
    s.locations["simulation.sensor"] = n->where();
  }
  if (const auto o = r.optional("online")) {
    if (sim.reference != Scenario::Simulation::Reference::online) o->fail("needs simulation.reference: online");
    io::read_table(*o, online_table(), sim.online);
    s.locations["simulation.online"] = o->where();
  }
  if (const auto p = r.optional("plant")) {
    io::read_table(*p, plant_table(), sim);
    s.locations["simulation.plant"] = p->where();
  }
  if (const auto t = r.optional("then")) {
    sim.then = t->as_string();
    if (sim.then.empty()) t->fail("must name a scenario file or a shipped scenario");
    s.locations["simulation.then"] = t->where();
  }
  if (const auto g = r.optional("grasp")) {
    if (sim.then.empty()) g->fail("a grasp needs simulation.then (the phase after it)");
    io::read_table(*g, grasp_table(), sim);
  }
}

/// The initial state must lie inside the state bounds (they hold from k = 1 on, so a
/// start outside them is infeasible or a mistake in the file).
void check_initial_in_bounds(const Scenario& s) {
  // Soft state bounds in the plan: a start outside them is the plan's to leave.
  if (s.planner.soft_state_bounds) return;
  const core::Model& model = *s.model.model;
  const std::vector<std::string> names = model.state_names();
  for (const core::StateGroup& g : model.state_groups()) {
    for (int i = g.offset; i < g.offset + g.size; ++i) {
      const double x = s.initial_state[i];
      if (x < s.bounds.state_lower[i] || x > s.bounds.state_upper[i]) {
        throw core::ValidationError(s.where("initial." + g.name),
                                    "component " + names[static_cast<std::size_t>(i)] + " = " + core::format_number(x) +
                                        " is outside the bounds [" + core::format_number(s.bounds.state_lower[i]) +
                                        ", " + core::format_number(s.bounds.state_upper[i]) + "] of bounds." + g.name);
      }
    }
  }
}

Scenario read_scenario(const YamlReader& root, const std::string& default_name) {
  require_known_keys(root, kTopLevelKeys);
  Scenario s;
  s.locations[""] = root.file();
  s.name = root.get_string("name", default_name);
  s.description = root.get_string("description", "");

  const YamlReader m = root["model"];
  if (!m.is_map()) m.fail("must be a map with family and the family's keys");
  const auto family_key = m.optional("family");
  if (family_key) s.model_family = family_key->as_string();
  const ModelFamily& family = model_family(s.model_family, family_key ? family_key->where() : m.where());
  s.model = family.build(m);
  m.reject_unknown_keys();
  s.model_yaml = m.dump();
  s.locations["model"] = m.where();
  const core::Model& model = *s.model.model;

  if (const auto h = root.optional("horizon")) {
    io::read_table(*h, horizon_table(), s, {"free_time"});
    s.locations["horizon"] = h->where();
    if (const auto f = h->optional("free_time")) {
      Scenario::FreeTime ft;
      io::read_table(*f, free_time_table(), ft);
      if (!f->has("min") || !f->has("max")) f->fail("needs min and max [s]");
      if (!(ft.max > ft.min)) (*f)["max"].fail("must be > min (got " + core::format_real(ft.max) + " <= " + core::format_real(ft.min) + ")");
      s.free_time = ft;
      s.locations["horizon.free_time"] = f->where();
    }
  }

  const YamlReader initial = root["initial"];
  s.initial_state = default_state(model);
  s.locations["initial"] = initial.where();
  read_state_map(initial, model, s.initial_state, nullptr, s);

  s.goal_state = default_state(model);
  s.goal_mask.assign(static_cast<std::size_t>(model.nx()), false);
  if (const auto g = root.optional("goal")) {
    s.locations["goal"] = g->where();
    read_state_map(*g, model, s.goal_state, &s.goal_mask, s);
  }

  const YamlReader cost = root["cost"];
  s.locations["cost"] = cost.where();
  read_cost(cost, s);

  s.bounds = unbounded(model);
  if (const auto b = root.optional("bounds")) {
    s.locations["bounds"] = b->where();
    read_bounds(*b, s, family, s.bounds);
  }
  if (const auto o = root.optional("obstacles")) {
    s.locations["obstacles"] = o->where();
    read_obstacles(*o, s);
    for (std::size_t i = 0; i < s.obstacles.size() && s.free_time; ++i) {
      // A free-time plan's stages have no fixed times to put a moving obstacle at.
      if (s.obstacles[i].time_varying()) {
        (*o)[i].fail("a moving or appearing obstacle cannot be planned with horizon.free_time");
      }
    }
  }
  s.controller.bounds = s.bounds;
  if (const auto c = root.optional("controller")) read_controller(*c, s, family);
  if (const auto p = root.optional("planner")) read_planner(*p, s.planner);
  if (const auto sim = root.optional("simulation")) read_simulation(*sim, s);

  check_initial_in_bounds(s);
  (void)build_planning_ocp(s);  // the OCP's own checks (obstacles, goal in bounds), located
  return s;
}

/// The scenario field an Ocp field concerns ("goal[py]" -> "goal.p").
std::string scenario_field(const Scenario& s, const std::string& ocp_field) {
  const auto starts = [&](const std::string& prefix) { return ocp_field.rfind(prefix, 0) == 0; };
  const auto group_of = [&](const std::string& component, const std::vector<std::string>& names) -> std::string {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] != component) continue;
      for (const core::StateGroup& g : s.model.model->state_groups()) {
        if (static_cast<int>(i) >= g.offset && static_cast<int>(i) < g.offset + g.size) return "." + g.name;
      }
    }
    return "";
  };
  const auto bracket = [&](std::size_t from) {
    const auto open = ocp_field.find('[', from);
    const auto close = ocp_field.find(']', open);
    return open == std::string::npos || close == std::string::npos ? std::string()
                                                                   : ocp_field.substr(open + 1, close - open - 1);
  };
  if (starts("obstacles[")) return ocp_field.substr(0, ocp_field.find(']') + 1);
  if (starts("goal[")) return "goal" + group_of(bracket(0), s.model.model->state_names());
  if (starts("initial_state")) return "initial" + (starts("initial_state.") ? ocp_field.substr(13) : "");
  if (starts("bounds.x")) return "bounds" + group_of(bracket(0), s.model.model->state_names());
  if (starts("bounds.u")) return "bounds.u";
  if (starts("parameters")) return "model";
  if (starts("stage_costs") || starts("terminal_costs")) return "cost";
  if (starts("horizon") || starts("dt")) return "horizon";
  return "";
}

double wrap_angle(double a) { return std::atan2(std::sin(a), std::cos(a)); }

/// How far from c along direction n the box [lower, upper] extends (inf if unbounded).
double room_along(const Eigen::Vector3d& c, const Eigen::Vector3d& n, const Eigen::Vector3d& lower,
                  const Eigen::Vector3d& upper) {
  double room = kInf;
  for (int i = 0; i < 3; ++i) {
    if (n[i] > 1e-12) room = std::min(room, (upper[i] - c[i]) / n[i]);
    if (n[i] < -1e-12) room = std::min(room, (lower[i] - c[i]) / n[i]);
  }
  return room;
}

/// The position group's slice of a state column, padded to 3-D with `pad`.
Eigen::Vector3d padded(const Eigen::Ref<const Eigen::VectorXd>& x, const core::StateGroup& p, double pad) {
  Eigen::Vector3d v = Eigen::Vector3d::Constant(pad);
  v.head(p.size) = x.segment(p.offset, p.size);
  return v;
}

/// Moves the positions (group p, 2-D or 3-D, of columns 1..N of x) that lie inside a
/// barrier sideways onto its surface (see initial_guess in the header).  A 2-D
/// position is the plane z = 0, where line x e_z is the in-plane normal.
void detour_obstacles(const core::Ocp& ocp, const core::StateGroup& p, const Eigen::VectorXd& from,
                      const Eigen::VectorXd& to, Eigen::MatrixXd& x) {
  const Eigen::Vector3d d = padded(to, p, 0.0) - padded(from, p, 0.0);
  if (d.norm() < 1e-12) return;
  const Eigen::Vector3d dir = d.normalized();
  Eigen::Vector3d side = dir.cross(Eigen::Vector3d::UnitZ());
  if (side.norm() < 1e-9) side = dir.cross(Eigen::Vector3d::UnitX());
  side.normalize();
  const Eigen::Vector3d lower = padded(ocp.state_lower(), p, -kInf);
  const Eigen::Vector3d upper = padded(ocp.state_upper(), p, kInf);
  for (const core::SphereObstacle& o : ocp.obstacles()) {
    const double r = o.barrier_radius();
    for (Eigen::Index k = 1; k < x.cols(); ++k) {
      // A moving obstacle where it is at the knot's time.
      const double t = ocp.time_origin() + ocp.time_at(static_cast<int>(std::min<Eigen::Index>(k, ocp.horizon())));
      if (!o.active_at(t)) continue;
      Eigen::Vector3d c = o.center_at(t);
      if (p.size == 2) c.z() = 0.0;
      const Eigen::Vector3d fallback =
          room_along(c, -side, lower, upper) > room_along(c, side, lower, upper) ? -side : side;
      const Eigen::Vector3d rel = padded(x.col(k), p, 0.0) - c;
      if (rel.norm() >= r) continue;
      const double along = rel.dot(dir);
      const Eigen::Vector3d perp = rel - along * dir;
      const Eigen::Vector3d n = perp.norm() > 1e-9 * r ? Eigen::Vector3d(perp.normalized()) : fallback;
      const Eigen::Vector3d moved = c + along * dir + std::sqrt(std::max(r * r - along * along, 0.0)) * n;
      for (int i = 0; i < p.size; ++i) x(p.offset + i, k) = moved[i];  // (a dynamic head() of a 3-vector trips GCC 12's -Warray-bounds under AVX)
    }
  }
}

}  // namespace

std::string Scenario::where(const std::string& field) const {
  std::string f = field;
  while (true) {
    const auto it = locations.find(f);
    if (it != locations.end()) return it->second;
    const auto cut = f.find_last_of(".[");
    if (cut == std::string::npos || f.empty()) break;
    f = f.substr(0, cut);
  }
  const auto root = locations.find("");
  return root != locations.end() ? root->second : file;
}

Scenario load_scenario(const std::string& path) {
  Scenario s = read_scenario(YamlReader::from_file(path), stem_of(path));
  s.file = path;
  std::ifstream in(path, std::ios::binary);
  s.source_yaml.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return s;
}

Scenario load_scenario_from_string(const std::string& yaml, const std::string& name) {
  Scenario s = read_scenario(YamlReader::from_string(yaml, name), stem_of(name));
  s.source_yaml = yaml;
  return s;
}

core::Ocp build_planning_ocp(const Scenario& s) {
  try {
    if (!s.model.model) throw core::ValidationError("model", "the scenario has no model");
    if (s.knots < 2)
      throw core::ValidationError("horizon.knots", "must be at least 2 (got " + std::to_string(s.knots) + ")");
    // horizon.free_time: the model's state gains the duration T (core/time_scaling.hpp),
    // free in [min, max] from the guess (knots - 1) dt clamped into them.
    const double nominal = (s.knots - 1) * s.dt;
    std::shared_ptr<const core::Model> model_ptr = s.model.model;
    if (s.free_time) model_ptr = std::make_shared<core::TimeScaledModel>(s.model.model, nominal);
    auto extended = [&](const Eigen::VectorXd& v, double last) {
      if (!s.free_time) return v;
      Eigen::VectorXd e(v.size() + 1);
      e << v, last;
      return e;
    };
    core::Ocp ocp(model_ptr, s.model.parameters, s.knots - 1, s.dt);
    const double guess_t = s.free_time ? std::clamp(nominal, s.free_time->min, s.free_time->max) : 0.0;
    ocp.set_initial_state(extended(s.initial_state, guess_t));
    ocp.set_state_reference(extended(s.cost.reference, 0.0));
    const core::Model& model = ocp.model();
    if (!s.cost.stage.empty()) ocp.add_stage_cost(core::tracking_cost(model, "scenario_stage", s.cost.stage));
    if (!s.cost.terminal.empty()) {
      ocp.add_terminal_cost(core::tracking_cost(model, "scenario_terminal", s.cost.terminal));
    }
    constexpr double kInf = std::numeric_limits<double>::infinity();
    ocp.set_state_bounds(extended(s.bounds.state_lower, -kInf), extended(s.bounds.state_upper, kInf));
    ocp.set_input_bounds(s.bounds.input_lower, s.bounds.input_upper);
    if (std::find(s.goal_mask.begin(), s.goal_mask.end(), true) != s.goal_mask.end()) {
      std::vector<bool> mask = s.goal_mask;
      if (s.free_time) mask.push_back(false);
      ocp.set_goal(extended(s.goal_state, 0.0), mask);
    }
    if (s.free_time) core::make_free_time(ocp, s.free_time->min, s.free_time->max, s.free_time->weight);
    for (const core::SphereObstacle& o : s.obstacles) ocp.add_obstacle(o, "p", s.planner.soft_obstacles);
    ocp.set_state_bounds_soft(s.planner.soft_state_bounds);
    ocp.validate();
    return ocp;
  } catch (const core::ValidationError& e) {
    const std::string field = scenario_field(s, e.field());
    const std::string where = s.where(field);
    if (where.empty()) throw;
    const std::string reason = std::string(e.what()).substr(e.field().size() + 2);
    const bool same = where.size() >= e.field().size() &&
                      where.compare(where.size() - e.field().size(), e.field().size(), e.field()) == 0;
    throw core::ValidationError(where, same ? reason : e.field() + ": " + reason);
  }
}

namespace {

/// The NMPC cost of eq. 5.33 on any model: W_p on state group "p", W_theta on the
/// orientation (the first quaternion group with controller.attitude_error, default
/// Delta Theta, else the first angle group), W_u on the input; terminal W_pN, W_thetaN.  Groups a model lacks are left out.
void add_nmpc_cost(core::Ocp& ocp, const Scenario::Controller& c) {
  const core::Model& model = ocp.model();
  std::optional<core::StateGroup> orientation;
  for (core::GroupKind kind : {core::GroupKind::quaternion, core::GroupKind::angle}) {
    for (const core::StateGroup& g : model.state_groups()) {
      if (!orientation && g.kind == kind) orientation = g;
    }
  }
  const auto p = find_group(model, "p");
  if (!p && !orientation) {
    throw core::ValidationError("controller", "the NMPC cost (eq. 5.33) weighs state group p and the orientation; model " +
                                                  model.name() + " has neither");
  }
  std::vector<core::ResidualSegment> stage, terminal;
  if (p) {
    stage.push_back({"p", c.W_p});
    terminal.push_back({"p", c.W_pN});
  }
  if (c.attitude_error != core::AttitudeResidual::dtheta && (!orientation || orientation->kind != core::GroupKind::quaternion)) {
    throw core::ValidationError("controller.attitude_error",
                                "model " + model.name() + " has no quaternion orientation (only dtheta applies)");
  }
  if (orientation) {
    stage.push_back({orientation->name, c.W_theta, c.attitude_error});
    terminal.push_back({orientation->name, c.W_thetaN, c.attitude_error});
  }
  stage.push_back({"u", c.W_u});
  ocp.add_stage_cost(core::tracking_cost(model, "nmpc_stage", stage));
  ocp.add_terminal_cost(core::tracking_cost(model, "nmpc_terminal", terminal));
}

}  // namespace

core::Ocp build_nmpc_ocp(const Scenario& s) {
  if (!s.model.model) throw core::ValidationError("model", "the scenario has no model");
  const Scenario::Controller& c = s.controller;
  if (c.N < 1) throw core::ValidationError("controller.N", "must be >= 1 (got " + std::to_string(c.N) + ")");
  if (!(c.ts > 0.0) || !std::isfinite(c.ts)) throw core::ValidationError("controller.ts", "must be > 0");
  core::Ocp ocp(s.model.model, s.model.parameters, c.N, c.ts);
  ocp.set_initial_state(s.initial_state);
  Eigen::VectorXd reference = s.initial_state;
  for (std::size_t i = 0; i < s.goal_mask.size(); ++i)
    if (s.goal_mask[i]) reference[static_cast<Eigen::Index>(i)] = s.goal_state[static_cast<Eigen::Index>(i)];
  ocp.set_state_reference(reference);
  add_nmpc_cost(ocp, c);
  // Scenarios built in code may leave controller.bounds empty: the scenario's bounds then.
  const ScenarioBounds& b = c.bounds.state_lower.size() == ocp.nx() ? c.bounds : s.bounds;
  ocp.set_state_bounds(b.state_lower, b.state_upper);
  ocp.set_input_bounds(b.input_lower, b.input_upper);
  if (c.obstacles) {
    for (core::SphereObstacle o : s.obstacles) {
      o.margin += c.obstacle_backoff;
      ocp.add_obstacle(o, "p", c.soft_obstacles);
    }
  }
  ocp.set_state_bounds_soft(c.soft_state_bounds);
  ocp.validate();
  return ocp;
}

core::Trajectory initial_guess(const Scenario& s, const core::Ocp& ocp) {
  const int n = ocp.horizon();
  const core::Model& model = ocp.model();
  core::Trajectory guess;
  guess.t.resize(static_cast<std::size_t>(n) + 1);
  guess.t[0] = 0.0;
  for (int k = 0; k < n; ++k)
    guess.t[static_cast<std::size_t>(k) + 1] =
        guess.t[static_cast<std::size_t>(k)] + ocp.time_steps()[static_cast<std::size_t>(k)];
  // The OCP's initial state: the scenario's, and a free-time OCP's guessed duration.
  Eigen::VectorXd from = ocp.initial_state();
  from.head(s.initial_state.size()) = s.initial_state;
  Eigen::VectorXd to = from;
  for (int i = 0; i < static_cast<int>(s.goal_mask.size()); ++i) {
    if (s.goal_mask[static_cast<std::size_t>(i)]) to[i] = s.goal_state[i];
  }
  guess.x.resize(model.nx(), n + 1);
  guess.u = Eigen::MatrixXd::Zero(model.nu(), n);
  const std::vector<core::StateGroup> groups = model.state_groups();
  for (int k = 0; k <= n; ++k) {
    const double a = static_cast<double>(k) / n;
    Eigen::Ref<Eigen::VectorXd> xk = guess.x.col(k);
    xk = (1.0 - a) * from + a * to;  // also components outside every group
    for (const core::StateGroup& g : groups) {
      if (g.kind == core::GroupKind::quaternion) {
        const Eigen::Quaterniond q0(from[g.offset], from[g.offset + 1], from[g.offset + 2], from[g.offset + 3]);
        const Eigen::Quaterniond q1(to[g.offset], to[g.offset + 1], to[g.offset + 2], to[g.offset + 3]);
        const Eigen::Quaterniond q = q0.normalized().slerp(a, q1.normalized());
        xk.segment<4>(g.offset) << q.w(), q.x(), q.y(), q.z();
      } else if (g.kind == core::GroupKind::angle) {
        xk[g.offset] = from[g.offset] + a * wrap_angle(to[g.offset] - from[g.offset]);
      }
    }
  }
  const auto p = find_group(model, "p");
  if (p && (p->size == 2 || p->size == 3) && p->kind == core::GroupKind::vector && !ocp.obstacles().empty()) {
    detour_obstacles(ocp, *p, from, to, guess.x);
  }
  std::vector<bool> quaternion(static_cast<std::size_t>(model.nx()), false);
  for (const core::StateGroup& g : groups) {
    if (g.kind == core::GroupKind::quaternion) std::fill_n(quaternion.begin() + g.offset, g.size, true);
  }
  for (int k = 1; k <= n; ++k) {
    for (int i = 0; i < model.nx(); ++i) {
      if (!quaternion[static_cast<std::size_t>(i)]) {
        guess.x(i, k) = std::clamp(guess.x(i, k), ocp.state_lower()[i], ocp.state_upper()[i]);
      }
    }
  }
  return guess;
}

std::string scenario_directory() { return data_directory() + "/problems/freeflyer/scenarios"; }

std::vector<std::string> scenario_directories() {
  return {scenario_directory(), data_directory() + "/problems/models/scenarios"};
}

std::vector<std::string> shipped_scenarios() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const std::string& dir : scenario_directories()) {
    for (const auto& entry : fs::directory_iterator(dir, ec)) {
      if (entry.is_regular_file() && entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
    }
  }
  std::sort(names.begin(), names.end());
  return names;
}

std::string resolve_scenario(const std::string& name_or_path) {
  std::error_code ec;
  if (fs::is_regular_file(name_or_path, ec)) return name_or_path;
  if (!name_or_path.empty() && name_or_path.find('/') == std::string::npos) {
    const std::string file = name_or_path.ends_with(".yaml") ? name_or_path : name_or_path + ".yaml";
    for (const std::string& dir : scenario_directories()) {
      const std::string candidate = dir + "/" + file;
      if (fs::is_regular_file(candidate, ec)) return candidate;
    }
  }
  throw core::ValidationError(
      "scenario", "no file or shipped scenario '" + name_or_path + "' (shipped: " + join(shipped_scenarios()) + ")");
}

}  // namespace ocplab::problems
