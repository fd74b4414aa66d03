#include "sim/experiment.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>

#include "core/quaternion.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/model_family.hpp"

namespace ocplab::sim {
namespace {

namespace fr = problems::freeflyer;
using problems::Scenario;
using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// "<file>:<line>: <field>" where the scenario recorded it, else its closest parent followed by the field.
std::string field_of(const Scenario& s, const std::string& field) {
  const std::string w = s.where(field);
  return w.ends_with(field) ? w : w + ": " + field;
}

std::string configuration_of(const Scenario& s) {
  if (s.model_family != "freeflyer" || !s.model.properties.contains("configuration")) {
    throw core::ValidationError(field_of(s, "model"), "the closed loop's plant flies the freeflyer family only (model " +
                                                      s.model_family + ")");
  }
  return s.model.properties["configuration"].get<std::string>();
}

/// The scenario with another freeflyer configuration (the input bounds of the
/// controller cut or repeated per vehicle: every vehicle has the same limits).
Scenario with_configuration(const Scenario& s, const std::string& configuration) {
  Scenario out = s;
  const auto yaml = problems::io::YamlReader::from_string("configuration: " + configuration, s.name);
  out.model = problems::model_family("freeflyer").build(yaml);
  const int nu = out.model.model->nu();
  auto resize = [&](problems::ScenarioBounds& b) {
    const Eigen::VectorXd lo = b.input_lower, hi = b.input_upper;
    b.input_lower.resize(nu);
    b.input_upper.resize(nu);
    for (int i = 0; i < nu; ++i) {
      b.input_lower[i] = lo[i % lo.size()];
      b.input_upper[i] = hi[i % hi.size()];
    }
  };
  resize(out.bounds);
  resize(out.controller.bounds);
  for (core::SphereObstacle& o : out.obstacles) o.clearance = out.model.clearance_radius;
  return out;
}

Eigen::Matrix3d rotation_of(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return Eigen::Quaterniond(x[6], x[7], x[8], x[9]).normalized().toRotationMatrix();
}

/// A free-flyer state moved to a point at body offset `o` of the same rigid body.
Eigen::VectorXd moved_state(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Vector3d& o) {
  Eigen::VectorXd y = x;
  const Eigen::Matrix3d r = rotation_of(x);
  const Eigen::Vector3d w = x.segment<3>(10);
  y.segment<3>(0) += r * o;
  y.segment<3>(3) += r * w.cross(o);
  return y;
}

/// The reference of a phase starting at t0: the plan (shifted to t0) or the
/// set points (waypoints) sampled on the controller's grid.
core::Trajectory phase_reference(const Scenario& s, const PlanProvider& planner, double t0, double duration,
                                 PhaseInfo& phase, core::Status& status, double& planning_s) {
  core::Trajectory ref;
  if (s.simulation.reference == Scenario::Simulation::Reference::plan) {
    if (!planner) throw core::ValidationError("planner", "no planner given for a plan reference");
    const auto t_plan = Clock::now();
    const backends::OcpResult plan = planner(s);
    planning_s += std::chrono::duration<double>(Clock::now() - t_plan).count();
    phase.plan_status = std::string(core::to_string(plan.summary.status.code));
    if (!plan.summary.status.ok() || plan.trajectory.x.cols() < 2) {
      status = plan.summary.status;
      status.message = "plan of " + s.name + " failed: " + core::describe(plan.summary.status);
      if (status.ok()) status.code = core::StatusCode::internal_error;
      return ref;
    }
    ref = plan.trajectory;
    for (double& t : ref.t) t += t0;
    return ref;
  }
  const double ts = s.controller.ts;
  const int n = static_cast<int>(std::ceil(duration / ts)) + s.controller.N + 2;
  const int nx = s.model.model->nx();
  ref.t.resize(static_cast<std::size_t>(n));
  ref.x.resize(nx, n);
  ref.u = Eigen::MatrixXd::Zero(s.model.model->nu(), n);
  Eigen::VectorXd setpoint = s.initial_state;
  for (std::size_t i = 0; i < s.goal_mask.size(); ++i) {
    if (s.goal_mask[i]) setpoint[static_cast<Eigen::Index>(i)] = s.goal_state[static_cast<Eigen::Index>(i)];
  }
  for (int k = 0; k < n; ++k) {
    const double t = k * ts;
    ref.t[static_cast<std::size_t>(k)] = t0 + t;
    const Eigen::VectorXd* x = &setpoint;
    for (const auto& w : s.simulation.waypoints) {
      if (w.t <= t + 1e-9) x = &w.state;
    }
    ref.x.col(k) = *x;
  }
  return ref;
}

double phase_duration(const Scenario& s, const core::Trajectory& ref, double t0) {
  if (s.simulation.duration > 0.0) return s.simulation.duration;
  if (s.simulation.reference == Scenario::Simulation::Reference::plan && !ref.t.empty()) return ref.t.back() - t0;
  return (s.knots - 1) * s.dt;
}

backends::rti::MpcOptions mpc_options(const Scenario& s) {
  backends::rti::MpcOptions o;
  o.rti.qp_solver = s.controller.qp_solver;
  o.rti.feedback_deadline_s = s.controller.deadline_s;
  backends::rti::set_scheme(o, s.controller.scheme);
  return o;
}

/// A phase's scenario with the perturbation's overrides of its controller.
Scenario phase_scenario(Scenario s, const Perturbation& pert) {
  if (pert.deadline_s) {
    if (!(*pert.deadline_s >= 0.0 && *pert.deadline_s < s.controller.ts)) {
      throw core::ValidationError("perturbation.deadline_s", "must lie in [0, controller.ts)");
    }
    if (s.controller.scheme == "sqp" && *pert.deadline_s > 0.0)
      throw core::ValidationError("perturbation.deadline_s", "controller.scheme sqp has no deadline");
    s.controller.deadline_s = *pert.deadline_s;
  }
  return s;
}

ClosedLoopOptions loop_options(const Scenario& s, const Perturbation& pert) {
  ClosedLoopOptions o;
  o.ts = s.controller.ts;
  o.deadline_s = s.controller.deadline_s;
  o.faults = pert.faults;
  using D = Scenario::Simulation::Delay;
  o.delay = s.simulation.delay == D::measured   ? DelayMode::measured
            : s.simulation.delay == D::constant ? DelayMode::constant
                                                : DelayMode::zero;
  o.delay_s = s.simulation.delay_s;
  o.noise = {s.simulation.noise_p, s.simulation.noise_v, s.simulation.noise_theta, s.simulation.noise_w};
  o.seed = s.simulation.seed;
  if (pert.noise) o.noise = *pert.noise;
  if (pert.seed) o.seed = *pert.seed;
  return o;
}

std::vector<fr::RotorAero> aero_for(const fr::RigidAssembly& a, const Scenario& s) {
  std::vector<fr::RotorAero> aero;
  for (const fr::VehicleMount& v : a.vehicles) {
    fr::RotorAero r = fr::rotor_aero_for(v.design);
    r.drag = s.simulation.drag;
    r.motor_lag = s.simulation.motor_lag;
    aero.push_back(r);
  }
  return aero;
}

/// The vehicle's CoM relative to the formation's common point (pair CoM), formation axes.
Eigen::Vector3d pair_offset(const fr::RigidAssembly& pair, const std::string& vehicle) {
  for (const fr::Body& b : pair.bodies) {
    if (b.name == vehicle) return b.position;
  }
  throw core::ValidationError("configuration", "the pair has no vehicle " + vehicle);
}

struct Phase {
  Scenario scenario;
  std::string configuration;
  std::vector<std::unique_ptr<backends::rti::MpcController>> mpcs;
  std::vector<LoopController> controllers;
  core::Trajectory reference;
  double t_start = 0.0, t_end = 0.0;
};

/// Builds the controllers of a phase on `plant` (bodies by name) and their references.
void make_controllers(Phase& ph, const Plant& plant) {
  const Scenario& s = ph.scenario;
  const std::string& config = ph.configuration;
  const auto own_mpc = [&](const Scenario& sc) {
    ph.mpcs.push_back(std::make_unique<backends::rti::MpcController>(problems::build_nmpc_ocp(sc), mpc_options(sc)));
    return ph.mpcs.back().get();
  };
  const std::vector<std::string> vehicles = plant.vehicle_names();
  if (config == "pair") {
    // Each vehicle: the single model, the pair plan moved to its own offset (Sec. 6.6.1).
    const fr::RigidAssembly pair = fr::pair_configuration();
    const Scenario single = with_configuration(s, "single");
    for (std::size_t v = 0; v < pair.vehicles.size(); ++v) {
      const std::string& name = pair.vehicles[v].name;
      backends::rti::MpcController* mpc = own_mpc(single);
      const Eigen::Vector3d o = pair_offset(pair, name);
      core::Trajectory ref;
      ref.t = ph.reference.t;
      ref.x.resize(13, ph.reference.x.cols());
      for (Eigen::Index k = 0; k < ref.x.cols(); ++k) ref.x.col(k) = moved_state(ph.reference.x.col(k), o);
      const int first = pair.vehicles[v].first_input;
      const int n = static_cast<int>(pair.vehicles[v].design.rotors.size());
      ref.u = ph.reference.u.middleRows(first, n);
      mpc->set_reference(std::move(ref));
      ph.controllers.push_back({name, mpc, name, false, {name}, 0});
    }
    return;
  }
  const bool unmodelled = config == "single" && plant.cluster_members(plant.cluster_of(vehicles.front())).size() > 1;
  if (config == "formation" && s.controller.formation == "distributed") {
    // One NMPC per vehicle, each solving the joint model, applying its own inputs (Sec. 6.6.2).
    const fr::RigidAssembly a = fr::formation_configuration();
    for (const fr::VehicleMount& v : a.vehicles) {
      backends::rti::MpcController* mpc = own_mpc(s);
      mpc->set_reference(ph.reference);
      ph.controllers.push_back({v.name, mpc, v.name, true, {v.name}, v.first_input});
    }
    return;
  }
  backends::rti::MpcController* mpc = own_mpc(s);
  mpc->set_reference(ph.reference);
  ph.controllers.push_back({config == "formation" ? "central" : vehicles.front(), mpc, vehicles.front(), !unmodelled,
                            config == "formation" ? vehicles : std::vector<std::string>{vehicles.front()}, 0});
}

/// Where the formation grasps its payload: the approach's goal, at rest.
Eigen::VectorXd pickup_pose(const Scenario& s) {
  Eigen::VectorXd pickup = s.initial_state;
  for (std::size_t i = 0; i < s.goal_mask.size(); ++i) {
    if (s.goal_mask[i]) pickup[static_cast<Eigen::Index>(i)] = s.goal_state[static_cast<Eigen::Index>(i)];
  }
  pickup.segment<3>(3).setZero();
  pickup.segment<3>(10).setZero();
  return pickup;
}

/// Payload bodies (not vehicles) with mass and inertia scaled.
void scale_payloads(std::vector<fr::Body>& bodies, double scale) {
  for (fr::Body& b : bodies) {
    if (b.vehicle) continue;
    b.mass *= scale;
    b.inertia *= scale;
  }
}

/// The state moved by a 12-vector error [dp, dv, dtheta, dw].
Eigen::VectorXd perturbed(const Eigen::VectorXd& x, const Eigen::VectorXd& e) {
  if (e.size() == 0) return x;
  Eigen::VectorXd y = x;
  y.segment<3>(0) += e.segment<3>(0);
  y.segment<3>(3) += e.segment<3>(3);
  const core::Quat<double> q = core::quat_normalized(
      core::quat_plus(core::Quat<double>{x[6], x[7], x[8], x[9]}, core::Vec3<double>{e[6], e[7], e[8]}));
  for (int i = 0; i < 4; ++i) y[6 + i] = q[static_cast<std::size_t>(i)];
  y.segment<3>(10) += e.segment<3>(9);
  return y;
}

/// The plant of the first phase, its measured point at the scenario's initial state
/// (moved by the perturbation's initial error).
Plant make_plant(const Scenario& s, const std::string& config, const std::string& plant_config,
                 const Perturbation& pert) {
  const PlantOptions options;
  const Eigen::VectorXd x0 = perturbed(s.initial_state, pert.initial_error);
  if (config == "pair") {
    // Two free vehicles at their offsets; with a next phase, the formation's payload
    // waiting at the pickup pose (the approach's goal) where the formation holds it.
    const fr::RigidAssembly pair = fr::pair_configuration();
    std::vector<PlantBody> bodies;
    for (const fr::Body& b : pair.bodies) {
      PlantBody pb;
      pb.body = b;
      pb.state = State13(moved_state(x0, b.position));
      bodies.push_back(std::move(pb));
    }
    if (!s.simulation.then.empty()) {
      const fr::RigidAssembly f = fr::formation_configuration();
      Eigen::Vector3d vehicles_mid = Eigen::Vector3d::Zero();
      for (const fr::VehicleMount& v : f.vehicles) vehicles_mid += f.bodies[static_cast<std::size_t>(f.vehicle_index(v.name))].position;
      vehicles_mid /= static_cast<double>(f.vehicles.size());
      const Eigen::VectorXd pickup = pickup_pose(s);
      std::vector<fr::Body> payloads = f.bodies;
      scale_payloads(payloads, pert.payload_scale);
      for (const fr::Body& b : payloads) {
        if (b.vehicle) continue;
        PlantBody pb;
        pb.body = b;
        pb.state = State13(moved_state(pickup, b.position - vehicles_mid));
        bodies.push_back(std::move(pb));
      }
    }
    for (PlantBody& b : bodies) {
      if (b.body.vehicle) {
        fr::RotorAero r = fr::rotor_aero_for(*b.body.vehicle);
        r.drag = s.simulation.drag;
        r.motor_lag = s.simulation.motor_lag;
        b.aero = {r};
      }
    }
    return Plant::from_bodies(std::move(bodies), options);
  }
  fr::RigidAssembly a = fr::configuration_by_name(plant_config);
  if (pert.payload_scale != 1.0) {
    std::vector<fr::Body> bodies = a.bodies;
    scale_payloads(bodies, pert.payload_scale);
    a = fr::compose(bodies);
  }
  State13 x = State13(x0);
  if (config != plant_config) {
    // The unmodelled payload: place the cluster so that the vehicle is at x0.
    Plant probe = Plant::from_assembly(a, x, aero_for(a, s), options);
    const State13 vehicle = probe.body_state(a.vehicles.front().name);
    x.segment<3>(0) += x0.segment<3>(0) - vehicle.segment<3>(0);
  }
  return Plant::from_assembly(a, x, aero_for(a, s), options);
}

void summarize(ExperimentResult& r, const std::vector<Scenario>& scenarios) {
  ExperimentSummary& sm = r.summary;
  std::vector<double> ep, ev, ea, ew, delay, fb, prep;
  sm.min_obstacle_clearance_m = kInf;
  for (std::size_t i = 0; i < r.records.size();) {
    // One tick: the records of the same time and phase.
    std::size_t j = i;
    while (j < r.records.size() && r.records[j].t == r.records[i].t && r.record_phase[j] == r.record_phase[i]) ++j;
    const Scenario& s = scenarios[static_cast<std::size_t>(r.record_phase[i])];
    for (std::size_t k = i; k < j; ++k) {
      const LoopRecord& rec = r.records[k];
      // Each measured body against the barriers of its own model's clearance radius.
      for (const core::SphereObstacle& o : s.obstacles) {
        sm.min_obstacle_clearance_m =
            std::min(sm.min_obstacle_clearance_m, (rec.x.head<3>() - o.center).norm() - o.barrier_radius());
      }
      ep.push_back(rec.e_p);
      ev.push_back(rec.e_v);
      ea.push_back(rec.e_att);
      ew.push_back(rec.e_w);
      delay.push_back(rec.delay_s);
      fb.push_back(rec.step.feedback_s);
      prep.push_back(rec.step.preparation_s);
      sm.energy += s.controller.ts * rec.u.squaredNorm();
      if (rec.step.source != backends::rti::ControlSource::optimal) ++sm.non_optimal_steps;
      if (rec.overrun) ++sm.overruns;
      sm.max_qp_iterations = std::max(sm.max_qp_iterations, rec.step.qp_iterations);
    }
    ++sm.steps;
    i = j;
  }
  sm.e_p = stats_of(ep);
  sm.e_v = stats_of(ev);
  sm.e_att = stats_of(ea);
  sm.e_w = stats_of(ew);
  sm.delay = stats_of(delay);
  sm.feedback = stats_of(fb);
  sm.preparation = stats_of(prep);
}

}  // namespace

Stats stats_of(std::vector<double> values) {
  Stats s;
  if (values.empty()) return s;
  double sum = 0.0, sq = 0.0;
  for (double v : values) {
    sum += v;
    sq += v * v;
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sq / n);
  std::sort(values.begin(), values.end());
  const auto at = [&](double q) {
    const std::size_t k = static_cast<std::size_t>(std::ceil(q * n)) - 1;
    return values[std::min(values.size() - 1, k)];
  };
  s.p50 = at(0.5);
  s.p99 = at(0.99);
  s.max = values.back();
  return s;
}

problems::Scenario load_next_phase(const problems::Scenario& s) {
  namespace fs = std::filesystem;
  std::string name = s.simulation.then;
  if (!s.file.empty()) {
    const fs::path sibling = fs::path(s.file).parent_path() / name;
    std::error_code ec;
    if (fs::is_regular_file(sibling, ec)) name = sibling.string();
    else if (fs::is_regular_file(sibling.string() + ".yaml", ec)) name = sibling.string() + ".yaml";
  }
  try {
    return problems::load_scenario(problems::resolve_scenario(name));
  } catch (const core::ValidationError& e) {
    throw core::ValidationError(field_of(s, "simulation.then"), e.what());
  }
}

ExperimentResult run_experiment(const Scenario& scenario, const PlanProvider& planner,
                                const ExperimentOptions& options) {
  const auto start = Clock::now();
  ExperimentResult result;
  std::vector<Scenario> scenarios;  // per phase

  const std::string config = configuration_of(scenario);
  const std::string plant_config =
      scenario.simulation.plant_configuration.empty() ? config : scenario.simulation.plant_configuration;
  const bool same = config == plant_config;
  if (!(same || (config == "single" && plant_config == "payload"))) {
    throw core::ValidationError(field_of(scenario, "simulation.plant"),
                                "plant configuration " + plant_config + " with model " + config +
                                    " is not supported (the same configuration, or model single with plant payload)");
  }
  if (!scenario.simulation.then.empty() && config != "pair") {
    throw core::ValidationError(field_of(scenario, "simulation.then"),
                                "a second phase follows the formation's approach (model configuration pair) only");
  }
  std::optional<Scenario> next;
  if (!scenario.simulation.then.empty()) {
    next = load_next_phase(scenario);
    if (configuration_of(*next) != "formation") {
      throw core::ValidationError(field_of(scenario, "simulation.then"),
                                  "the phase after the grasp must fly model configuration formation");
    }
  }
  const Perturbation& pert = options.perturbation;
  if (pert.initial_error.size() != 0 && pert.initial_error.size() != 12) {
    throw core::ValidationError("perturbation.initial_error", "expected 12 entries (dp, dv, dtheta, dw)");
  }
  if (!(pert.payload_scale > 0.0) || !std::isfinite(pert.payload_scale)) {
    throw core::ValidationError("perturbation.payload_scale", "must be positive and finite");
  }
  Plant plant = make_plant(scenario, config, plant_config, pert);
  if (pert.force.squaredNorm() > 0.0 || pert.torque.squaredNorm() > 0.0) {
    plant.set_disturbance(plant.vehicle_names().front(), pert.force, pert.torque);
  }
  auto finish = [&]() -> ExperimentResult {
    summarize(result, scenarios);
    result.plant = plant.counters();
    result.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count() - result.planning_time_s;
    return std::move(result);
  };

  auto fly = [&](Phase& ph, bool initialize, bool until_grasp) -> bool {
    const int index = static_cast<int>(result.phases.size());
    PhaseInfo info;
    info.scenario = ph.scenario.name;
    core::Status st;
    ph.reference = phase_reference(ph.scenario, planner, ph.t_start, 0.0, info, st, result.planning_time_s);
    if (st.ok() && ph.scenario.simulation.reference == Scenario::Simulation::Reference::setpoint) {
      const double d = phase_duration(ph.scenario, ph.reference, ph.t_start);
      ph.reference = phase_reference(ph.scenario, planner, ph.t_start, d, info, st, result.planning_time_s);
    }
    info.t_start = ph.t_start;
    // The clearance of a phase is measured on what its controllers measure: in the
    // approach each vehicle inside its own sphere (r_clear of a single vehicle).
    scenarios.push_back(ph.configuration == "pair" ? with_configuration(ph.scenario, "single") : ph.scenario);
    if (!st.ok()) {
      info.t_end = ph.t_start;
      result.phases.push_back(info);
      result.status = st;
      return false;
    }
    ph.t_end = ph.t_start + phase_duration(ph.scenario, ph.reference, ph.t_start);
    make_controllers(ph, plant);
    for (const LoopController& c : ph.controllers) info.controllers.push_back(c.name);
    ClosedLoop loop(plant, loop_options(ph.scenario, options.perturbation));
    loop.bind(ph.controllers, initialize);
    const double deadline = until_grasp ? ph.t_end + ph.scenario.simulation.grasp_timeout : ph.t_end;
    const std::size_t first = result.records.size();
    auto collect = [&] {
      for (std::size_t k = result.records.size() - first; k < loop.records().size(); ++k) {
        result.records.push_back(loop.records()[k]);
        result.record_phase.push_back(index);
      }
    };
    auto grasp_ready = [&] {
      if (plant.time() + 0.5 * loop.options().ts < ph.t_end) return false;
      const Eigen::VectorXd pickup = pickup_pose(ph.scenario);
      for (const LoopController& c : ph.controllers) {
        const Eigen::Vector3d o = pair_offset(fr::pair_configuration(), c.measured_body);
        const Eigen::VectorXd target = moved_state(pickup, o);
        const Eigen::VectorXd x = loop.measure(c);
        if ((x.head<3>() - target.head<3>()).norm() > ph.scenario.simulation.grasp_tolerance_p) return false;
        if ((x.segment<3>(3) - target.segment<3>(3)).norm() > ph.scenario.simulation.grasp_tolerance_v) return false;
      }
      return true;
    };
    bool ok = true;
    while (plant.time() + 0.5 * loop.options().ts < deadline) {
      const core::Status s = loop.step();
      if (!s.ok()) {
        result.status = s;
        ok = false;
        break;
      }
      bool finite = true;
      for (std::size_t k = loop.records().size() - ph.controllers.size(); k < loop.records().size(); ++k) {
        finite = finite && loop.records()[k].x.allFinite();
      }
      if (!finite) {
        result.status = {core::StatusCode::nan_detected, core::NanOrigin::model, 0, "the plant state became non-finite"};
        ok = false;
        break;
      }
      if (options.progress) options.progress(plant.time(), deadline, loop.records().back());
      if (until_grasp && grasp_ready()) break;
    }
    collect();
    info.t_end = plant.time();
    result.phases.push_back(info);
    if (ok && until_grasp && !grasp_ready()) {
      result.status = {core::StatusCode::no_progress, core::NanOrigin::none, 0,
                       "the vehicles did not reach the pickup pose within " +
                           core::format_number(ph.scenario.simulation.grasp_timeout) + " s of the approach's end"};
      ok = false;
    }
    return ok;
  };

  // Bad input has been rejected above (ValidationError); from here on a failure
  // ends the run with a status, whatever throws.
  try {
    Phase first;
    first.scenario = phase_scenario(scenario, pert);
    first.configuration = config;
    first.t_start = 0.0;
    if (!fly(first, true, next.has_value())) return finish();
    if (next) {
      // The grasp: every vehicle and the payload joined where they are (momentum kept).
      GraspEvent& g = result.grasp;
      g.t = plant.time();
      g.linear_momentum_before = plant.linear_momentum();
      g.angular_momentum_before = plant.angular_momentum();
      const std::vector<std::string> bodies = plant.body_names();
      const std::vector<std::string> vehicles = plant.vehicle_names();
      for (const std::string& b : bodies) {
        if (b != vehicles.front()) plant.attach(vehicles.front(), b);
      }
      g.linear_momentum_after = plant.linear_momentum();
      g.angular_momentum_after = plant.angular_momentum();
      Phase second;
      second.scenario = phase_scenario(*next, pert);
      second.configuration = "formation";
      second.t_start = plant.time();
      // The transport's plan is the offline one from its file (Sec. 6.6: two problems);
      // the NMPC takes it up from wherever the grasp left the formation.
      if (!fly(second, true, false)) return finish();
      g.model_switches = static_cast<int>(second.controllers.size());
    }
  } catch (const core::ValidationError& e) {
    // A phase's controller rejected its problem (e.g. an OCP the RTI does not support).
    result.status = {core::StatusCode::invalid_input, core::NanOrigin::none, 0, e.what()};
    return finish();
  } catch (const std::exception& e) {
    result.status = {core::StatusCode::internal_error, core::NanOrigin::none, 0, e.what()};
    return finish();
  }
  result.status = core::Status::Success();
  return finish();
}

}  // namespace ocplab::sim
