// The free-flyer's flight (control/flight.hpp): the high-fidelity plant of rigid
// clusters (sim/plant.hpp) and the thesis's cases.
//
//   The model is a named configuration or a model.assembly; its case
//   (problems/freeflyer/assembly_spec.hpp) picks the flight, for any number of vehicles:
//   model single/payload/formation, plant the same: one rigid cluster; one
//       controller (a formation: one per vehicle, each solving the joint model
//       and applying its own inputs, or one central controller);
//   model single, plant payload: the unmodelled payload (Fig. 6.14): the
//       controller measures the vehicle's own CoM and does not know the payload;
//   model pair (formation approach, Sec. 6.6.1; any assembly of vehicles without
//       payload): free vehicles, each with the single-vehicle NMPC tracking the
//       plan moved by its own offset; with simulation.then the `then` phase's
//       payloads wait at the pickup pose, are grasped when every vehicle arrives
//       (all bodies attached: momentum kept) and the experiment continues with
//       the `then` scenario (transport: its formation model, Sec. 6.6.2) from
//       where the grasp happened.
#include <Eigen/Geometry>
#include <memory>
#include <utility>

#include "control/flight.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/assembly_spec.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/model_family.hpp"
#include "sim/plant.hpp"

namespace ocplab::control {
namespace {

namespace fr = problems::freeflyer;
using problems::Scenario;

/// The free-flyer state's groups, from its model: position, velocity, attitude, rate.
struct RigidLayout {
  explicit RigidLayout(const core::Model& m) : p(m.group("p")), v(m.group("v")), q(m.group("q")), w(m.group("w")) {}
  core::StateGroup p, v, q, w;
};

std::string configuration_of(const Scenario& s) {
  if (!s.model.properties.contains("configuration")) {
    throw core::ValidationError(field_of(s, "model"), "the free-flyer model has no configuration");
  }
  return s.model.properties["configuration"].get<std::string>();
}

/// The rigid assembly of the scenario's model (its configuration or model.assembly).
fr::RigidAssembly assembly_of(const Scenario& s) { return fr::assembly_of(s.model.properties); }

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

/// A free-flyer state moved to a point at body offset `o` of the same rigid body.
Eigen::VectorXd moved_state(const RigidLayout& l, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Vector3d& o) {
  Eigen::VectorXd y = x;
  const Eigen::Matrix3d r =
      Eigen::Quaterniond(x[l.q.offset], x[l.q.offset + 1], x[l.q.offset + 2], x[l.q.offset + 3]).normalized().toRotationMatrix();
  const Eigen::Vector3d w = x.segment<3>(l.w.offset);
  y.segment<3>(l.p.offset) += r * o;
  y.segment<3>(l.v.offset) += r * w.cross(o);
  return y;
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

/// Builds the controllers of a phase on `plant` (bodies by name) and their references.
void build_controllers(Phase& ph, const sim::Plant& plant) {
  const Scenario& s = ph.scenario;
  const std::string& config = ph.configuration;
  const auto own_mpc = [&](const Scenario& sc) {
    ph.mpcs.push_back(std::make_unique<MpcController>(problems::build_nmpc_ocp(sc), mpc_options(sc)));
    return ph.mpcs.back().get();
  };
  const std::vector<std::string> vehicles = plant.vehicle_names();
  if (config == "pair") {
    // Each vehicle: the single model, the pair plan moved to its own offset (Sec. 6.6.1).
    const fr::RigidAssembly pair = assembly_of(s);
    const Scenario single = with_configuration(s, "single");
    for (std::size_t v = 0; v < pair.vehicles.size(); ++v) {
      const std::string& name = pair.vehicles[v].name;
      MpcController* mpc = own_mpc(single);
      const Eigen::Vector3d o = pair_offset(pair, name);
      core::Trajectory ref;
      ref.t = ph.reference.t;
      ref.x.resize(ph.reference.x.rows(), ph.reference.x.cols());
      const RigidLayout layout(*single.model.model);
      for (Eigen::Index k = 0; k < ref.x.cols(); ++k) ref.x.col(k) = moved_state(layout, ph.reference.x.col(k), o);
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
    const fr::RigidAssembly a = assembly_of(s);
    for (const fr::VehicleMount& v : a.vehicles) {
      MpcController* mpc = own_mpc(s);
      mpc->set_reference(ph.reference);
      ph.controllers.push_back({v.name, mpc, v.name, true, {v.name}, v.first_input});
    }
    return;
  }
  MpcController* mpc = own_mpc(s);
  mpc->set_reference(ph.reference);
  ph.controllers.push_back({config == "formation" ? "central" : vehicles.front(), mpc, vehicles.front(), !unmodelled,
                            config == "formation" ? vehicles : std::vector<std::string>{vehicles.front()}, 0});
}

/// Where the formation grasps its payload: the approach's goal, at rest.
Eigen::VectorXd pickup_pose(const Scenario& s) {
  const RigidLayout l(*s.model.model);
  Eigen::VectorXd pickup = s.initial_state;
  for (std::size_t i = 0; i < s.goal_mask.size(); ++i) {
    if (s.goal_mask[i]) pickup[static_cast<Eigen::Index>(i)] = s.goal_state[static_cast<Eigen::Index>(i)];
  }
  pickup.segment<3>(l.v.offset).setZero();
  pickup.segment<3>(l.w.offset).setZero();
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

/// The plant of the first phase, its measured point at the scenario's initial state
/// (moved by the perturbation's initial error).
sim::Plant build_plant(const Scenario& s, const std::string& config, const std::string& plant_config,
                       const Perturbation& pert) {
  const sim::PlantOptions options;
  const RigidLayout layout(*s.model.model);
  const Eigen::VectorXd x0 = perturbed_state(*s.model.model, s.initial_state, pert.initial_error);
  if (config == "pair") {
    // The free vehicles at their offsets; with a next phase, its payloads waiting at
    // the pickup pose (the approach's goal) where the next phase's assembly holds them.
    const fr::RigidAssembly pair = assembly_of(s);
    std::vector<sim::PlantBody> bodies;
    for (const fr::Body& b : pair.bodies) {
      sim::PlantBody pb;
      pb.body = b;
      pb.state = sim::State13(moved_state(layout, x0, b.position));
      bodies.push_back(std::move(pb));
    }
    if (!s.simulation.then.empty()) {
      const fr::RigidAssembly f = assembly_of(load_next_phase(s));
      Eigen::Vector3d vehicles_mid = Eigen::Vector3d::Zero();
      for (const fr::VehicleMount& v : f.vehicles) vehicles_mid += f.bodies[static_cast<std::size_t>(f.vehicle_index(v.name))].position;
      vehicles_mid /= static_cast<double>(f.vehicles.size());
      const Eigen::VectorXd pickup = pickup_pose(s);
      std::vector<fr::Body> payloads = f.bodies;
      scale_payloads(payloads, pert.payload_scale);
      for (const fr::Body& b : payloads) {
        if (b.vehicle) continue;
        sim::PlantBody pb;
        pb.body = b;
        pb.state = sim::State13(moved_state(layout, pickup, b.position - vehicles_mid));
        bodies.push_back(std::move(pb));
      }
    }
    for (sim::PlantBody& b : bodies) {
      if (b.body.vehicle) {
        fr::RotorAero r = fr::rotor_aero_for(*b.body.vehicle);
        r.drag = s.simulation.drag;
        r.motor_lag = s.simulation.motor_lag;
        b.aero = {r};
      }
    }
    return sim::Plant::from_bodies(std::move(bodies), options);
  }
  fr::RigidAssembly a = plant_config == config ? assembly_of(s) : fr::configuration_by_name(plant_config);
  if (pert.payload_scale != 1.0) {
    std::vector<fr::Body> bodies = a.bodies;
    scale_payloads(bodies, pert.payload_scale);
    a = fr::compose(bodies);
  }
  sim::State13 x = sim::State13(x0);
  if (config != plant_config) {
    // The unmodelled payload: place the cluster so that the vehicle is at x0.
    sim::Plant probe = sim::Plant::from_assembly(a, x, aero_for(a, s), options);
    const sim::State13 vehicle = probe.body_state(a.vehicles.front().name);
    x.segment<3>(layout.p.offset) += x0.segment<3>(layout.p.offset) - vehicle.segment<3>(layout.p.offset);
  }
  return sim::Plant::from_assembly(a, x, aero_for(a, s), options);
}


const sim::Plant& rigid(const sim::System& system) {
  const auto* plant = dynamic_cast<const sim::Plant*>(&system);
  if (plant == nullptr) throw core::ValidationError("plant", "the free-flyer flies on its rigid-cluster plant");
  return *plant;
}

sim::Plant& rigid(sim::System& system) { return const_cast<sim::Plant&>(rigid(std::as_const(system))); }

/// A vehicle's mount relative to the vehicles' mean: name, CoM offset, axes.
struct RelativeMount {
  std::string name;
  Eigen::Vector3d offset;
  Eigen::Matrix3d rotation;
};

std::vector<RelativeMount> vehicle_layout(const fr::RigidAssembly& a) {
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();
  for (const fr::VehicleMount& v : a.vehicles) mid += v.offset;
  mid /= static_cast<double>(a.vehicles.size());
  std::vector<RelativeMount> out;
  for (const fr::VehicleMount& v : a.vehicles) out.push_back({v.name, v.offset - mid, v.rotation});
  return out;
}

/// The grasp joins the approach's vehicles where they stand: the next phase's
/// assembly must hold the same vehicles (names, order) at the same relative mounts.
void check_same_vehicles(const Scenario& approach, const Scenario& next) {
  const auto a = vehicle_layout(assembly_of(approach));
  const auto b = vehicle_layout(assembly_of(next));
  bool same = a.size() == b.size();
  for (std::size_t i = 0; same && i < a.size(); ++i) {
    same = a[i].name == b[i].name && (a[i].offset - b[i].offset).norm() <= 1e-9 &&
           (a[i].rotation - b[i].rotation).norm() <= 1e-9;
  }
  if (!same) {
    throw core::ValidationError(field_of(approach, "simulation.then"),
                                "the phase after the grasp must hold the approach's vehicles (same names, order, "
                                "relative positions and orientations)");
  }
}

class FreeflyerFlight final : public Flight {
 public:
  std::string configuration(const Scenario& s) const override { return configuration_of(s); }

  std::vector<Scenario> following_phases(const Scenario& s) const override {
    const std::string config = configuration_of(s);
    const std::string plant_config = plant_configuration(s);
    if (s.model.properties.contains("assembly") && !s.simulation.plant_configuration.empty()) {
      throw core::ValidationError(field_of(s, "simulation.plant.configuration"),
                                  "a model.assembly flies on its own bodies: leave the plant's configuration out");
    }
    if (!(config == plant_config || (config == "single" && plant_config == "payload"))) {
      throw core::ValidationError(field_of(s, "simulation.plant"),
                                  "plant configuration " + plant_config + " with model " + config +
                                      " is not supported (the same configuration, or model single with plant payload)");
    }
    if (s.simulation.then.empty()) return {};
    if (config != "pair") {
      throw core::ValidationError(field_of(s, "simulation.then"),
                                  "a second phase follows the formation's approach (model configuration pair) only");
    }
    Scenario next = load_next_phase(s);
    if (next.model_family != "freeflyer" || configuration_of(next) != "formation") {
      throw core::ValidationError(field_of(s, "simulation.then"),
                                  "the phase after the grasp must fly a formation (several vehicles and a payload)");
    }
    check_same_vehicles(s, next);
    return {std::move(next)};
  }

  std::unique_ptr<sim::System> make_plant(const Scenario& s, const Perturbation& pert) const override {
    auto plant = std::make_unique<sim::Plant>(build_plant(s, configuration_of(s), plant_configuration(s), pert));
    if (pert.force.squaredNorm() > 0.0 || pert.torque.squaredNorm() > 0.0) {
      plant->set_disturbance(plant->vehicle_names().front(), pert.force, pert.torque);
    }
    return plant;
  }

  void make_controllers(Phase& ph, const sim::System& plant) const override {
    build_controllers(ph, rigid(plant));
  }

  Scenario clearance_scenario(const Phase& ph) const override {
    // In the approach each vehicle is measured inside its own sphere (r_clear of a single vehicle).
    return ph.configuration == "pair" ? with_configuration(ph.scenario, "single") : ph.scenario;
  }

  bool event_ready(const Phase& ph, const ClosedLoop& loop) const override {
    // Every vehicle at its pickup position, at rest relative to it.
    const Eigen::VectorXd pickup = pickup_pose(ph.scenario);
    const RigidLayout l(ph.controllers.front().mpc->ocp().model());
    const fr::RigidAssembly approach = assembly_of(ph.scenario);
    for (const LoopController& c : ph.controllers) {
      const Eigen::VectorXd target = moved_state(l, pickup, pair_offset(approach, c.measured_body));
      const Eigen::VectorXd x = loop.measure(c);
      if ((x.segment<3>(l.p.offset) - target.segment<3>(l.p.offset)).norm() > ph.scenario.simulation.grasp_tolerance_p) return false;
      if ((x.segment<3>(l.v.offset) - target.segment<3>(l.v.offset)).norm() > ph.scenario.simulation.grasp_tolerance_v) return false;
    }
    return true;
  }

  std::string transition(sim::System& system, GraspEvent& g) const override {
    // The grasp: every vehicle and the payload joined where they are (momentum kept).
    sim::Plant& plant = rigid(system);
    g.t = plant.time();
    g.linear_momentum_before = plant.linear_momentum();
    g.angular_momentum_before = plant.angular_momentum();
    const std::vector<std::string> vehicles = plant.vehicle_names();
    for (const std::string& b : plant.body_names()) {
      if (b != vehicles.front()) plant.attach(vehicles.front(), b);
    }
    g.linear_momentum_after = plant.linear_momentum();
    g.angular_momentum_after = plant.angular_momentum();
    return "formation";
  }

  FaultTarget fault_target(const Scenario& s) const override {
    const std::string config = configuration_of(s);
    const std::string plant_config = plant_configuration(s);
    const fr::RigidAssembly a = plant_config == config ? assembly_of(s) : fr::configuration_by_name(plant_config);
    const fr::VehicleMount& v = a.vehicles.front();
    return {v.name, static_cast<int>(v.design.rotors.size())};
  }

 private:
  static std::string plant_configuration(const Scenario& s) {
    return s.simulation.plant_configuration.empty() ? configuration_of(s) : s.simulation.plant_configuration;
  }
};

}  // namespace

const Flight& freeflyer_flight() {
  static const FreeflyerFlight flight;
  return flight;
}

}  // namespace ocplab::control
