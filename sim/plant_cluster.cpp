#include "sim/plant_cluster.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <array>

#include "core/quaternion.hpp"

namespace ocplab::sim::detail {

void Cluster::init(const State13& x13, const std::vector<std::vector<double>>& speeds,
                   const integrators::CvodeOptions& options) {
  inertia_inverse = assembly.inertia.inverse();
  int n = 13;
  for (ClusterVehicle& v : vehicles) {
    if (v.aero.motor_lag) {
      v.speed_offset = n;
      n += static_cast<int>(v.rotors.size());
    } else {
      v.speed_offset = -1;
    }
  }
  x.assign(static_cast<std::size_t>(n), 0.0);
  for (int i = 0; i < 13; ++i) x[static_cast<std::size_t>(i)] = x13[i];
  for (std::size_t v = 0; v < vehicles.size(); ++v) {
    if (vehicles[v].speed_offset < 0) continue;
    for (std::size_t k = 0; k < vehicles[v].rotors.size(); ++k) {
      x[static_cast<std::size_t>(vehicles[v].speed_offset) + k] = speeds[v][k];
    }
  }
  cvode = std::make_unique<integrators::Cvode>(*this, options);
  needs_reset = true;
}

std::span<const double> Cluster::speeds(std::span<const double> xs, int v) const {
  const ClusterVehicle& veh = vehicles[static_cast<std::size_t>(v)];
  if (veh.speed_offset < 0) return veh.command;
  return xs.subspan(static_cast<std::size_t>(veh.speed_offset), veh.rotors.size());
}

namespace {
core::Vec3<double> vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
}  // namespace

problems::freeflyer::RotorWrench Cluster::rotor_wrench(std::span<const double> xs, int v) const {
  const core::Quat<double> q = core::quat_normalized(core::Quat<double>{xs[6], xs[7], xs[8], xs[9]});
  const Eigen::Vector3d v_body =
      Eigen::Vector3d(core::rotate_inverse(q, core::Vec3<double>{xs[3], xs[4], xs[5]}).data());
  const Eigen::Vector3d w_body(xs[10], xs[11], xs[12]);
  const ClusterVehicle& veh = vehicles[static_cast<std::size_t>(v)];
  return problems::freeflyer::rotor_wrench(veh.aero, veh.rotors, speeds(xs, v), v_body, w_body);
}

bool Cluster::rhs(double /*t*/, std::span<const double> xs, std::span<double> xdot) const {
  const core::Quat<double> q_raw{xs[6], xs[7], xs[8], xs[9]};
  const core::Quat<double> q = core::quat_normalized(q_raw);
  const core::Vec3<double> v_world{xs[3], xs[4], xs[5]};
  const core::Vec3<double> w{xs[10], xs[11], xs[12]};
  const core::Vec3<double> v_body = core::rotate_inverse(q, v_world);

  std::array<double, 6> thrust{};
  std::array<double, 6> drag{};
  for (std::size_t v = 0; v < vehicles.size(); ++v) {
    problems::freeflyer::accumulate_rotor_wrench<double>(vehicles[v].aero, vehicles[v].rotors,
                                                         speeds(xs, static_cast<int>(v)), v_body, w, thrust, drag);
  }
  Eigen::Vector3d force_body(thrust[0] + drag[0], thrust[1] + drag[1], thrust[2] + drag[2]);
  Eigen::Vector3d moment_body(thrust[3] + drag[3], thrust[4] + drag[4], thrust[5] + drag[5]);
  for (const ClusterLoad& load : loads) {
    const Eigen::Vector3d f_body(core::rotate_inverse(q, vec(load.force)).data());
    const Eigen::Vector3d t_body(core::rotate_inverse(q, vec(load.torque)).data());
    force_body += f_body;
    moment_body += t_body + load.offset.cross(f_body);
  }

  const core::Vec3<double> acc = core::rotate(q, vec(force_body));
  const Eigen::Vector3d w_e(w[0], w[1], w[2]);
  const Eigen::Vector3d wdot = inertia_inverse * (moment_body - w_e.cross(assembly.inertia * w_e));
  const core::Quat<double> qdot = core::quat_kinematics(q_raw, w);
  const double inv_mass = 1.0 / assembly.mass;
  for (int i = 0; i < 3; ++i) {
    xdot[static_cast<std::size_t>(i)] = xs[static_cast<std::size_t>(3 + i)];
    xdot[static_cast<std::size_t>(3 + i)] = acc[static_cast<std::size_t>(i)] * inv_mass;
    xdot[static_cast<std::size_t>(10 + i)] = wdot[i];
  }
  for (int i = 0; i < 4; ++i) xdot[static_cast<std::size_t>(6 + i)] = qdot[static_cast<std::size_t>(i)];
  for (const ClusterVehicle& veh : vehicles) {
    if (veh.speed_offset < 0) continue;
    for (std::size_t k = 0; k < veh.rotors.size(); ++k) {
      const auto idx = static_cast<std::size_t>(veh.speed_offset) + k;
      xdot[idx] = problems::freeflyer::motor_lag_rate(veh.aero, veh.command[k], xs[idx]);
    }
  }
  return true;
}

}  // namespace ocplab::sim::detail
