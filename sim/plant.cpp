#include "sim/plant.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/validation.hpp"
#include "problems/freeflyer/vehicle.hpp"
#include "sim/plant_cluster.hpp"

namespace ocplab::sim {

namespace fr = problems::freeflyer;

struct Plant::BodyRecord {
  fr::Body body;  // name, mass, inertia (own CoM, own axes), vehicle; position/rotation unused
  fr::RotorAero aero;
  int cluster = -1;
  int slot = -1;  // index in the cluster's members
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // disturbance at the CoM, world [N]
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // world [N m]
  std::vector<double> command;  // clamped [rpm] (vehicles)
  std::vector<double> speed;    // rotor speeds [rpm] as of the last sync (vehicles with motor lag)
  double shaft_energy = 0.0;    // [J] (vehicles)
};

/// A member's motion in the world: CoM position and velocity, attitude, angular velocity.
struct Plant::MemberMotion {
  int body = -1;
  Eigen::Vector3d position;
  Eigen::Vector3d velocity;
  Eigen::Matrix3d rotation;  // world <- body axes
  Eigen::Vector4d q;         // the same as [w x y z]
  Eigen::Vector3d w_world;
  Eigen::Vector3d w_body;
};

namespace {

constexpr double kQuaternionDrift = 1e-9;  // PlantOptions::renormalize_quaternions

Eigen::Quaterniond quat_of(const double* x) { return Eigen::Quaterniond(x[6], x[7], x[8], x[9]).normalized(); }
Eigen::Vector4d vec4(const Eigen::Quaterniond& q) { return {q.w(), q.x(), q.y(), q.z()}; }

/// Runs f and re-throws its ValidationError with `prefix` prepended to the field.
template <class F>
auto prefixed(const std::string& prefix, F&& f) {
  try {
    return f();
  } catch (const core::ValidationError& e) {
    const std::string what = e.what();
    throw core::ValidationError(prefix + e.field(), what.substr(std::min(what.size(), e.field().size() + 2)));
  }
}

State13 checked_state(const std::string& field, const State13& x) {
  core::require_finite(field + ".p", Eigen::Vector3d(x.segment<3>(0)));
  core::require_finite(field + ".v", Eigen::Vector3d(x.segment<3>(3)));
  core::require_unit_quaternion(field + ".q", Eigen::Vector4d(x.segment<4>(6)));
  core::require_finite(field + ".w", Eigen::Vector3d(x.segment<3>(10)));
  State13 out = x;
  out.segment<4>(6).normalize();
  return out;
}

}  // namespace

bool PlantOptions::is_valid(std::string* error) const {
  std::string inner;
  if (cvode.is_valid(&inner)) return true;
  if (error != nullptr) *error = "cvode." + inner;
  return false;
}

Plant::Plant(const PlantOptions& options, int /*tag*/) : options_(options) {
  core::require_valid("options", options_);
}

Plant::Plant(std::vector<PlantCluster> clusters, const PlantOptions& options) : Plant(options, 0) {
  if (clusters.empty()) throw core::ValidationError("clusters", "a plant needs at least one body");
  for (std::size_t k = 0; k < clusters.size(); ++k) {
    add_cluster("clusters[" + std::to_string(k) + "]", std::move(clusters[k]));
  }
  reindex();
}

Plant Plant::from_bodies(std::vector<PlantBody> bodies, const PlantOptions& options) {
  if (bodies.empty()) throw core::ValidationError("bodies", "a plant needs at least one body");
  Plant plant(options, 0);
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const std::string prefix = "bodies[" + std::to_string(i) + "]";
    fr::Body& b = bodies[i].body;
    if (b.name.empty()) throw core::ValidationError(prefix + ".name", "must not be empty");
    for (std::size_t j = 0; j < i; ++j) {
      if (bodies[j].body.name == b.name) {
        throw core::ValidationError(prefix + ".name", "duplicate body name '" + b.name + "'");
      }
    }
    core::require_positive(prefix + ".mass", b.mass);
    core::require_spd(prefix + ".inertia", b.inertia);  // a free body needs rotational inertia
    if (b.vehicle) b.vehicle->validate(prefix + ".vehicle");
    const State13 x = checked_state("initial_state[" + b.name + "]", bodies[i].state);
    b.position.setZero();
    b.rotation.setIdentity();
    PlantCluster pc;
    pc.assembly = fr::compose({b});
    pc.state = x;
    pc.aero = std::move(bodies[i].aero);
    plant.add_cluster(prefix, std::move(pc));
  }
  plant.reindex();
  return plant;
}

Plant Plant::from_assembly(const fr::RigidAssembly& assembly, const State13& state, std::vector<fr::RotorAero> aero,
                           const PlantOptions& options) {
  std::vector<PlantCluster> clusters(1);
  clusters[0].assembly = assembly;
  clusters[0].state = state;
  clusters[0].aero = std::move(aero);
  return Plant(std::move(clusters), options);
}

Plant::Plant(Plant&&) noexcept = default;
Plant& Plant::operator=(Plant&&) noexcept = default;
Plant::~Plant() = default;

void Plant::add_cluster(const std::string& prefix, PlantCluster pc) {
  fr::RigidAssembly a = prefixed(prefix + ".", [&] { return fr::compose(pc.assembly.bodies); });
  State13 x = checked_state(prefix + ".state", pc.state);
  if (!pc.aero.empty() && pc.aero.size() != a.vehicles.size()) {
    throw core::ValidationError(prefix + ".aero", "expected " + std::to_string(a.vehicles.size()) +
                                                      " entries, one per vehicle (got " +
                                                      std::to_string(pc.aero.size()) + ")");
  }
  // compose() re-centres the bodies on the composite CoM; a.com is that CoM in the given frame.
  x.segment<3>(0) += quat_of(x.data()).toRotationMatrix() * a.com;
  a.com.setZero();

  std::vector<int> members;
  for (std::size_t k = 0; k < a.bodies.size(); ++k) {
    const fr::Body& b = a.bodies[k];
    for (const BodyRecord& other : bodies_) {
      if (other.body.name == b.name) {
        throw core::ValidationError(prefix + ".bodies[" + std::to_string(k) + "].name",
                                    "duplicate body name '" + b.name + "' in the plant");
      }
    }
    BodyRecord r;
    r.body = b;
    r.body.position.setZero();
    r.body.rotation.setIdentity();
    if (b.vehicle) {
      int v = 0;
      while (a.vehicles[static_cast<std::size_t>(v)].name != b.name) ++v;
      r.aero = pc.aero.empty() ? fr::rotor_aero_for(*b.vehicle) : pc.aero[static_cast<std::size_t>(v)];
      r.aero.validate(pc.aero.empty() ? prefix + ".bodies[" + std::to_string(k) + "].aero"
                                      : prefix + ".aero[" + std::to_string(v) + "]");
      r.command.assign(b.vehicle->rotors.size(), 0.0);
      r.speed.assign(b.vehicle->rotors.size(), 0.0);
    }
    members.push_back(static_cast<int>(bodies_.size()));
    bodies_.push_back(std::move(r));
  }
  for (std::size_t i = 0; i < members.size(); ++i) {
    for (std::size_t j = i + 1; j < members.size(); ++j) joints_.insert({members[i], members[j]});
  }
  clusters_.push_back(make_cluster(std::move(members), std::move(a), x));
}

std::unique_ptr<detail::Cluster> Plant::make_cluster(std::vector<int> members, fr::RigidAssembly assembly,
                                                     const State13& x13) const {
  auto c = std::make_unique<detail::Cluster>();
  c->members = std::move(members);
  c->assembly = std::move(assembly);
  std::vector<std::vector<double>> speeds;
  for (const fr::VehicleMount& m : c->assembly.vehicles) {
    std::size_t k = 0;
    while (c->assembly.bodies[k].name != m.name) ++k;
    const BodyRecord& r = bodies_[static_cast<std::size_t>(c->members[k])];
    detail::ClusterVehicle v;
    v.body = c->members[k];
    v.rotors = fr::mounted_rotors(m);
    v.aero = r.aero;
    v.command = r.command;
    c->vehicles.push_back(std::move(v));
    speeds.push_back(r.speed);
  }
  refresh_loads(*c);
  c->init(x13, speeds, options_.cvode);
  return c;
}

void Plant::refresh_loads(detail::Cluster& c) const {
  c.loads.clear();
  for (std::size_t k = 0; k < c.members.size(); ++k) {
    const BodyRecord& r = bodies_[static_cast<std::size_t>(c.members[k])];
    if (r.force.isZero(0.0) && r.torque.isZero(0.0)) continue;
    c.loads.push_back({c.assembly.bodies[k].position, r.force, r.torque});
  }
  c.needs_reset = true;
}

void Plant::reindex() {
  for (std::size_t ci = 0; ci < clusters_.size(); ++ci) {
    const auto& members = clusters_[ci]->members;
    for (std::size_t k = 0; k < members.size(); ++k) {
      bodies_[static_cast<std::size_t>(members[k])].cluster = static_cast<int>(ci);
      bodies_[static_cast<std::size_t>(members[k])].slot = static_cast<int>(k);
    }
  }
}

void Plant::sync_speeds() {
  for (const auto& c : clusters_) {
    for (const detail::ClusterVehicle& v : c->vehicles) {
      if (v.speed_offset < 0) continue;
      const auto s = c->speeds(c->x, static_cast<int>(&v - c->vehicles.data()));
      bodies_[static_cast<std::size_t>(v.body)].speed.assign(s.begin(), s.end());
    }
  }
}

int Plant::body_index(const std::string& name, const std::string& field) const {
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    if (bodies_[i].body.name == name) return static_cast<int>(i);
  }
  throw core::ValidationError(field, "unknown body '" + name + "'");
}

int Plant::vehicle_slot(int body, const std::string& field) const {
  const BodyRecord& r = bodies_[static_cast<std::size_t>(body)];
  const auto& vehicles = clusters_[static_cast<std::size_t>(r.cluster)]->vehicles;
  for (std::size_t v = 0; v < vehicles.size(); ++v) {
    if (vehicles[v].body == body) return static_cast<int>(v);
  }
  throw core::ValidationError(field, "'" + r.body.name + "' is not a vehicle");
}

std::vector<Plant::MemberMotion> Plant::member_motions(const detail::Cluster& c) const {
  const Eigen::Quaterniond q = quat_of(c.x.data());
  const Eigen::Matrix3d rot = q.toRotationMatrix();
  const Eigen::Vector3d p(c.x[0], c.x[1], c.x[2]);
  const Eigen::Vector3d v(c.x[3], c.x[4], c.x[5]);
  const Eigen::Vector3d w(c.x[10], c.x[11], c.x[12]);
  std::vector<MemberMotion> out;
  for (std::size_t k = 0; k < c.members.size(); ++k) {
    const fr::Body& placed = c.assembly.bodies[k];
    MemberMotion m;
    m.body = c.members[k];
    m.position = p + rot * placed.position;
    m.velocity = v + rot * w.cross(placed.position);
    m.rotation = rot * placed.rotation;
    m.q = vec4((q * Eigen::Quaterniond(placed.rotation)).normalized());
    m.w_world = rot * w;
    m.w_body = placed.rotation.transpose() * w;
    out.push_back(m);
  }
  return out;
}

std::unique_ptr<detail::Cluster> Plant::merge(const std::vector<MemberMotion>& members,
                                              const Eigen::Vector3d& frame_p, const Eigen::Vector4d& frame_q) const {
  std::vector<int> ids;
  for (const MemberMotion& m : members) ids.push_back(m.body);
  if (members.size() == 1) {
    const MemberMotion& m = members[0];
    fr::Body b = bodies_[static_cast<std::size_t>(m.body)].body;
    State13 x;
    x << m.position, m.velocity, m.q, m.w_body;
    return make_cluster(std::move(ids), fr::compose({b}), x);
  }
  const Eigen::Quaterniond qf(frame_q[0], frame_q[1], frame_q[2], frame_q[3]);
  const Eigen::Matrix3d rf = qf.toRotationMatrix();
  std::vector<fr::Body> placed;
  for (const MemberMotion& m : members) {
    fr::Body b = bodies_[static_cast<std::size_t>(m.body)].body;
    b.position = rf.transpose() * (m.position - frame_p);
    b.rotation = rf.transpose() * m.rotation;
    placed.push_back(std::move(b));
  }
  fr::RigidAssembly a = fr::compose(placed);
  const Eigen::Vector3d com = frame_p + rf * a.com;
  a.com.setZero();
  Eigen::Vector3d momentum = Eigen::Vector3d::Zero();
  for (const MemberMotion& m : members) momentum += bodies_[static_cast<std::size_t>(m.body)].body.mass * m.velocity;
  const Eigen::Vector3d v = momentum / a.mass;
  // Angular momentum about the new CoM: sum R_i J_i R_i^T w_i + m_i (c_i - c) x (v_i - v).
  Eigen::Vector3d l = Eigen::Vector3d::Zero();
  for (const MemberMotion& m : members) {
    const fr::Body& b = bodies_[static_cast<std::size_t>(m.body)].body;
    l += m.rotation * (b.inertia * (m.rotation.transpose() * m.w_world)) +
         b.mass * (m.position - com).cross(m.velocity - v);
  }
  const Eigen::Vector3d w_body = a.inertia.ldlt().solve(rf.transpose() * l);
  State13 x;
  x << com, v, frame_q, w_body;
  return make_cluster(std::move(ids), std::move(a), x);
}

void Plant::attach(const std::string& a, const std::string& b) {
  const int ia = body_index(a, "attach");
  const int ib = body_index(b, "attach");
  if (ia == ib) throw core::ValidationError("attach", "cannot attach '" + a + "' to itself");
  const auto joint = std::minmax(ia, ib);
  const int ca = bodies_[static_cast<std::size_t>(ia)].cluster;
  const int cb = bodies_[static_cast<std::size_t>(ib)].cluster;
  if (ca == cb) {
    joints_.insert(joint);
    return;
  }
  sync_speeds();
  const detail::Cluster& first = *clusters_[static_cast<std::size_t>(ca)];
  std::vector<MemberMotion> motions = member_motions(first);
  const std::vector<MemberMotion> second = member_motions(*clusters_[static_cast<std::size_t>(cb)]);
  motions.insert(motions.end(), second.begin(), second.end());
  auto merged = merge(motions, Eigen::Vector3d(first.x[0], first.x[1], first.x[2]),
                      vec4(quat_of(first.x.data())));
  joints_.insert(joint);
  clusters_.erase(clusters_.begin() + std::max(ca, cb));
  clusters_.erase(clusters_.begin() + std::min(ca, cb));
  clusters_.push_back(std::move(merged));
  reindex();
}

void Plant::detach(const std::string& body) {
  const int i = body_index(body, "detach");
  std::set<std::pair<int, int>> remaining;
  for (const auto& j : joints_) {
    if (j.first != i && j.second != i) remaining.insert(j);
  }
  if (remaining.size() == joints_.size()) {
    throw core::ValidationError("detach", "'" + body + "' is not attached to anything");
  }
  const int ci = bodies_[static_cast<std::size_t>(i)].cluster;
  const detail::Cluster& old = *clusters_[static_cast<std::size_t>(ci)];
  // Connected parts of the old cluster under the remaining joints (union-find over slots).
  const std::size_t n = old.members.size();
  std::vector<std::size_t> root(n);
  std::iota(root.begin(), root.end(), std::size_t{0});
  const auto find = [&](std::size_t k) {
    while (root[k] != k) k = root[k] = root[root[k]];
    return k;
  };
  for (const auto& j : remaining) {
    const int sa = bodies_[static_cast<std::size_t>(j.first)].slot;
    const int sb = bodies_[static_cast<std::size_t>(j.second)].slot;
    if (bodies_[static_cast<std::size_t>(j.first)].cluster != ci) continue;
    root[find(static_cast<std::size_t>(sa))] = find(static_cast<std::size_t>(sb));
  }
  sync_speeds();
  const std::vector<MemberMotion> motions = member_motions(old);
  std::vector<std::vector<MemberMotion>> parts;
  std::vector<std::size_t> part_root;
  for (std::size_t k = 0; k < n; ++k) {
    const std::size_t r = find(k);
    const auto it = std::find(part_root.begin(), part_root.end(), r);
    if (it == part_root.end()) {
      part_root.push_back(r);
      parts.push_back({motions[k]});
    } else {
      parts[static_cast<std::size_t>(it - part_root.begin())].push_back(motions[k]);
    }
  }
  const Eigen::Vector3d frame_p(old.x[0], old.x[1], old.x[2]);
  const Eigen::Vector4d frame_q = vec4(quat_of(old.x.data()));
  std::vector<std::unique_ptr<detail::Cluster>> made;
  for (const auto& part : parts) {
    if (part.size() == 1) {
      const fr::Body& b = bodies_[static_cast<std::size_t>(part[0].body)].body;
      if (b.inertia.isZero(0.0)) {
        throw core::ValidationError("detach", "'" + b.name + "' would be a free body without rotational inertia");
      }
    }
    made.push_back(merge(part, frame_p, frame_q));
  }
  joints_ = std::move(remaining);
  clusters_.erase(clusters_.begin() + ci);
  for (auto& c : made) clusters_.push_back(std::move(c));
  reindex();
}

void Plant::store_commands(int body, std::span<const double> rpm, const std::string& field) {
  BodyRecord& r = bodies_[static_cast<std::size_t>(body)];
  const int slot = vehicle_slot(body, field);
  if (rpm.size() != r.command.size()) {
    throw core::ValidationError(field, "expected " + std::to_string(r.command.size()) + " rotor speeds (got " +
                                           std::to_string(rpm.size()) + ")");
  }
  for (std::size_t k = 0; k < rpm.size(); ++k) core::require_finite(field + "[" + std::to_string(k) + "]", rpm[k]);
  detail::Cluster& c = *clusters_[static_cast<std::size_t>(r.cluster)];
  detail::ClusterVehicle& v = c.vehicles[static_cast<std::size_t>(slot)];
  for (std::size_t k = 0; k < rpm.size(); ++k) {
    const double cmd = fr::clamp_rotor_command(rpm[k], r.body.vehicle->max_rpm);
    if (cmd != v.command[k] && options_.restart_on_command) c.needs_reset = true;
    r.command[k] = v.command[k] = cmd;
  }
}

void Plant::set_commands(const std::string& vehicle, std::span<const double> rpm) {
  store_commands(body_index(vehicle, "vehicle"), rpm, "commands[" + vehicle + "]");
}

void Plant::set_commands(std::span<const double> rpm) {
  if (static_cast<int>(rpm.size()) != num_inputs()) {
    throw core::ValidationError("commands", "expected " + std::to_string(num_inputs()) + " rotor speeds (got " +
                                                std::to_string(rpm.size()) + ")");
  }
  for (std::size_t k = 0; k < rpm.size(); ++k) core::require_finite("commands[" + std::to_string(k) + "]", rpm[k]);
  std::size_t first = 0;
  for (std::size_t i = 0; i < bodies_.size(); ++i) {
    if (!bodies_[i].body.vehicle) continue;
    const std::size_t n = bodies_[i].command.size();
    store_commands(static_cast<int>(i), rpm.subspan(first, n), "commands");
    first += n;
  }
}

Eigen::VectorXd Plant::measure(const std::string& point, bool whole) const {
  return Eigen::VectorXd(whole ? cluster_state(cluster_of(point)) : body_state(point));
}

int Plant::actuator_inputs(const std::string& vehicle) const {
  const int i = body_index(vehicle, "vehicle");
  vehicle_slot(i, "vehicle");
  return static_cast<int>(bodies_[static_cast<std::size_t>(i)].command.size());
}

void Plant::apply(const std::string& vehicle, std::span<const double> force) {
  const int i = body_index(vehicle, "vehicle");
  const BodyRecord& b = bodies_[static_cast<std::size_t>(i)];
  if (!b.body.vehicle) throw core::ValidationError("vehicle", "body '" + vehicle + "' is not a vehicle");
  rpm_.resize(force.size());
  for (std::size_t k = 0; k < force.size(); ++k) rpm_[k] = fr::force_to_rpm(force[k], b.body.vehicle->lambda_rpm);
  store_commands(i, rpm_, "commands[" + vehicle + "]");
}

void Plant::set_rotor_speeds_rpm(const std::string& vehicle, std::span<const double> rpm) {
  const int i = body_index(vehicle, "vehicle");
  store_commands(i, rpm, "rotor_speeds[" + vehicle + "]");
  BodyRecord& r = bodies_[static_cast<std::size_t>(i)];
  detail::Cluster& c = *clusters_[static_cast<std::size_t>(r.cluster)];
  const detail::ClusterVehicle& v = c.vehicles[static_cast<std::size_t>(vehicle_slot(i, "vehicle"))];
  r.speed = r.command;
  if (v.speed_offset >= 0) {
    std::copy(r.command.begin(), r.command.end(), c.x.begin() + v.speed_offset);
    c.needs_reset = true;
  }
}

void Plant::set_disturbance(const std::string& body, const Eigen::Vector3d& force, const Eigen::Vector3d& torque) {
  const int i = body_index(body, "body");
  core::require_finite("disturbance[" + body + "].force", force);
  core::require_finite("disturbance[" + body + "].torque", torque);
  BodyRecord& r = bodies_[static_cast<std::size_t>(i)];
  r.force = force;
  r.torque = torque;
  refresh_loads(*clusters_[static_cast<std::size_t>(r.cluster)]);
}

void Plant::count(detail::Cluster& c) {
  counters_.add(c.cvode->stats(), c.counted);
}

void Plant::restart(detail::Cluster& c, double t) {
  c.cvode->reset(t, c.rigid_state());
  c.needs_reset = false;
  c.counted = {};
  ++counters_.restarts;
}

core::Status Plant::advance(double dt, bool renormalize, double hold) {
  if (!std::isfinite(dt) || dt < 0.0) {
    throw core::ValidationError("dt", "must be finite and non-negative (got " + core::format_number(dt) + ")");
  }
  if (dt == 0.0) return core::Status::Success();
  ++counters_.advances;
  const double t_out = time_ + dt;
  saved_.resize(clusters_.size());
  for (std::size_t k = 0; k < clusters_.size(); ++k) saved_[k] = clusters_[k]->x;
  for (std::size_t k = 0; k < clusters_.size(); ++k) {
    detail::Cluster& c = *clusters_[k];
    c.begin_segment(time_);
    if (c.needs_reset) {
      if (options_.renormalize_quaternions) Eigen::Map<Eigen::Vector4d>(c.x.data() + 6).normalize();
      restart(c, time_);
    }
    integrators::CvodeResult result = c.cvode->advance(t_out, c.rigid_state(), time_ + hold);
    count(c);
    if (result.status.ok()) {
      // The rotor speeds at t_out, exactly (reversing rotors that passed zero counted).
      c.lagged_speeds(t_out, std::span<double>(c.x).subspan(13));
      counters_.lag_switches += c.zero_crossings(t_out);
    }
    if (!result.status.ok()) {
      ++counters_.failures;
      for (std::size_t j = 0; j < clusters_.size(); ++j) {
        clusters_[j]->x = saved_[j];
        clusters_[j]->needs_reset = true;
      }
      std::string names;
      for (const std::string& m : cluster_members(static_cast<int>(k))) names += (names.empty() ? "" : ", ") + m;
      result.status.message = "plant cluster " + std::to_string(k) + " (" + names + "): " + result.status.message;
      return result.status;
    }
  }
  // Every cluster advanced: the rotors' shaft energy over [time_, t_out], from the speeds at time_.
  for (std::size_t k = 0; k < clusters_.size(); ++k) {
    const detail::Cluster& c = *clusters_[k];
    for (std::size_t v = 0; v < c.vehicles.size(); ++v) {
      const detail::ClusterVehicle& veh = c.vehicles[v];
      const std::span<const double> s0 = c.speeds(saved_[k], static_cast<int>(v));
      double e = 0.0;
      for (std::size_t i = 0; i < veh.command.size(); ++i) e += fr::rotor_shaft_energy(veh.aero, veh.command[i], s0[i], dt);
      bodies_[static_cast<std::size_t>(veh.body)].shaft_energy += e;
    }
  }
  // A quaternion drifting off the unit sphere is renormalized (and its CVODE restarted) once
  // its norm is off by kQuaternionDrift; a cluster restarting anyway (its commands changed)
  // is renormalized at that restart, off by less.
  for (const auto& c : clusters_) {
    if (!options_.renormalize_quaternions || !renormalize) break;
    if (std::abs(Eigen::Map<Eigen::Vector4d>(c->x.data() + 6).norm() - 1.0) > kQuaternionDrift) c->needs_reset = true;
  }
  time_ = t_out;
  return core::Status::Success();
}

std::vector<std::string> Plant::body_names() const {
  std::vector<std::string> out;
  for (const BodyRecord& r : bodies_) out.push_back(r.body.name);
  return out;
}

std::vector<std::string> Plant::vehicle_names() const {
  std::vector<std::string> out;
  for (const BodyRecord& r : bodies_) {
    if (r.body.vehicle) out.push_back(r.body.name);
  }
  return out;
}

int Plant::num_inputs() const {
  std::size_t n = 0;
  for (const BodyRecord& r : bodies_) n += r.command.size();
  return static_cast<int>(n);
}

std::vector<double> Plant::commands(const std::string& vehicle) const {
  const int i = body_index(vehicle, "vehicle");
  vehicle_slot(i, "vehicle");
  return bodies_[static_cast<std::size_t>(i)].command;
}

std::vector<double> Plant::rotor_speeds_rpm(const std::string& vehicle) const {
  const int i = body_index(vehicle, "vehicle");
  const detail::Cluster& c = *clusters_[static_cast<std::size_t>(bodies_[static_cast<std::size_t>(i)].cluster)];
  const auto s = c.speeds(c.x, vehicle_slot(i, "vehicle"));
  return {s.begin(), s.end()};
}

State13 Plant::body_state(const std::string& body) const {
  const BodyRecord& r = bodies_[static_cast<std::size_t>(body_index(body, "body"))];
  const MemberMotion m = member_motions(*clusters_[static_cast<std::size_t>(r.cluster)])[static_cast<std::size_t>(r.slot)];
  State13 x;
  x << m.position, m.velocity, m.q, m.w_body;
  return x;
}

int Plant::cluster_of(const std::string& body) const {
  return bodies_[static_cast<std::size_t>(body_index(body, "body"))].cluster;
}

std::vector<std::string> Plant::cluster_members(int cluster) const {
  std::vector<std::string> out;
  for (int b : clusters_.at(static_cast<std::size_t>(cluster))->members) {
    out.push_back(bodies_[static_cast<std::size_t>(b)].body.name);
  }
  return out;
}

State13 Plant::cluster_state(int cluster) const { return clusters_.at(static_cast<std::size_t>(cluster))->state13(); }

const fr::RigidAssembly& Plant::cluster_assembly(int cluster) const {
  return clusters_.at(static_cast<std::size_t>(cluster))->assembly;
}

Eigen::VectorXd Plant::cluster_derivative(int cluster) const {
  const detail::Cluster& c = *clusters_.at(static_cast<std::size_t>(cluster));
  Eigen::VectorXd d(static_cast<Eigen::Index>(c.x.size()));
  c.derivative(std::span<double>(d.data(), static_cast<std::size_t>(d.size())));
  return d;
}

ClusterAcceleration Plant::acceleration(const std::string& body) const {
  const Eigen::VectorXd d = cluster_derivative(cluster_of(body));
  return {d.segment<3>(3), d.segment<3>(10)};
}

fr::RotorWrench Plant::rotor_wrench(const std::string& vehicle) const {
  const int i = body_index(vehicle, "vehicle");
  const detail::Cluster& c = *clusters_[static_cast<std::size_t>(bodies_[static_cast<std::size_t>(i)].cluster)];
  return c.rotor_wrench(c.x, vehicle_slot(i, "vehicle"));
}

double Plant::shaft_energy_J() const {
  double e = 0.0;
  for (const BodyRecord& r : bodies_) e += r.shaft_energy;
  return e;
}

double Plant::shaft_energy_J(const std::string& vehicle) const {
  const int i = body_index(vehicle, "vehicle");
  vehicle_slot(i, "vehicle");
  return bodies_[static_cast<std::size_t>(i)].shaft_energy;
}

double Plant::shaft_power_W() const {
  double p = 0.0;
  for (const auto& c : clusters_) {
    for (std::size_t v = 0; v < c->vehicles.size(); ++v) {
      for (const double s : c->speeds(c->x, static_cast<int>(v))) p += fr::rotor_shaft_power(c->vehicles[v].aero, s);
    }
  }
  return p;
}

Eigen::Vector3d Plant::linear_momentum() const {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (const auto& c : clusters_) p += c->assembly.mass * Eigen::Vector3d(c->x[3], c->x[4], c->x[5]);
  return p;
}

Eigen::Vector3d Plant::angular_momentum() const {
  Eigen::Vector3d l = Eigen::Vector3d::Zero();
  for (const auto& c : clusters_) {
    const Eigen::Vector3d p(c->x[0], c->x[1], c->x[2]);
    const Eigen::Vector3d v(c->x[3], c->x[4], c->x[5]);
    const Eigen::Vector3d w(c->x[10], c->x[11], c->x[12]);
    l += quat_of(c->x.data()).toRotationMatrix() * (c->assembly.inertia * w) + c->assembly.mass * p.cross(v);
  }
  return l;
}

double Plant::kinetic_energy() const {
  double e = 0.0;
  for (const auto& c : clusters_) {
    const Eigen::Vector3d v(c->x[3], c->x[4], c->x[5]);
    const Eigen::Vector3d w(c->x[10], c->x[11], c->x[12]);
    e += 0.5 * c->assembly.mass * v.squaredNorm() + 0.5 * w.dot(c->assembly.inertia * w);
  }
  return e;
}

}  // namespace ocplab::sim
