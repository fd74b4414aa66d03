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
  segment_speed.assign(x.begin() + 13, x.end());
  speed_scratch.assign(x.size() - 13, 0.0);
  cvode = std::make_unique<integrators::Cvode>(*this, options);
  needs_reset = true;
}

void Cluster::begin_segment(double t) {
  segment_t0 = t;
  std::copy(x.begin() + 13, x.end(), segment_speed.begin());
}

void Cluster::lagged_speeds(double t, std::span<double> out) const {
  const double dt = t - segment_t0;
  for (const ClusterVehicle& veh : vehicles) {
    if (veh.speed_offset < 0) continue;
    for (std::size_t k = 0; k < veh.rotors.size(); ++k) {
      const std::size_t i = static_cast<std::size_t>(veh.speed_offset - 13) + k;
      out[i] = problems::freeflyer::motor_lag_speed(veh.aero, veh.command[k], segment_speed[i], dt);
    }
  }
}

int Cluster::zero_crossings(double t) const {
  int crossed = 0;
  for (const ClusterVehicle& veh : vehicles) {
    if (veh.speed_offset < 0) continue;
    for (std::size_t k = 0; k < veh.rotors.size(); ++k) {
      const std::size_t i = static_cast<std::size_t>(veh.speed_offset - 13) + k;
      if (problems::freeflyer::motor_lag_zero_time(veh.aero, veh.command[k], segment_speed[i]) < t - segment_t0) ++crossed;
    }
  }
  return crossed;
}

std::span<const double> Cluster::speeds(std::span<const double> xs, int v) const {
  const ClusterVehicle& veh = vehicles[static_cast<std::size_t>(v)];
  if (veh.speed_offset < 0) return veh.command;
  return xs.subspan(static_cast<std::size_t>(veh.speed_offset), veh.rotors.size());
}


problems::freeflyer::RotorWrench Cluster::rotor_wrench(std::span<const double> xs, int v) const {
  const core::Quat<double> q = core::quat_normalized(core::Quat<double>{xs[6], xs[7], xs[8], xs[9]});
  const Eigen::Vector3d v_body =
      Eigen::Vector3d(core::rotate_inverse(q, core::Vec3<double>{xs[3], xs[4], xs[5]}).data());
  const Eigen::Vector3d w_body(xs[10], xs[11], xs[12]);
  const ClusterVehicle& veh = vehicles[static_cast<std::size_t>(v)];
  return problems::freeflyer::rotor_wrench(veh.aero, veh.rotors, speeds(xs, v), v_body, w_body);
}

template <class T>
void Cluster::eval(std::span<const T> xs, std::span<const double> speeds, std::span<T> xdot) const {
  using core::Quat;
  using core::Vec3;
  const Quat<T> q_raw{xs[6], xs[7], xs[8], xs[9]};
  const Quat<T> q = core::quat_normalized(q_raw);
  const Vec3<T> v_world{xs[3], xs[4], xs[5]};
  const Vec3<T> w{xs[10], xs[11], xs[12]};
  const Vec3<T> v_body = core::rotate_inverse(q, v_world);

  std::array<T, 6> thrust{};
  std::array<T, 6> drag{};
  std::array<T, kMaxRotors> rpm{};
  for (const ClusterVehicle& veh : vehicles) {
    const std::size_t n = veh.rotors.size();
    for (std::size_t k = 0; k < n; ++k) {
      rpm[k] = T(veh.speed_offset < 0 ? veh.command[k] : speeds[static_cast<std::size_t>(veh.speed_offset - 13) + k]);
    }
    problems::freeflyer::accumulate_rotor_wrench<T>(veh.aero, veh.rotors, std::span<const T>(rpm.data(), n), v_body,
                                                    w, thrust, drag);
  }
  Vec3<T> force{thrust[0] + drag[0], thrust[1] + drag[1], thrust[2] + drag[2]};
  Vec3<T> moment{thrust[3] + drag[3], thrust[4] + drag[4], thrust[5] + drag[5]};
  for (const ClusterLoad& load : loads) {
    const Vec3<T> f = core::rotate_inverse(q, Vec3<T>{T(load.force.x()), T(load.force.y()), T(load.force.z())});
    const Vec3<T> tq = core::rotate_inverse(q, Vec3<T>{T(load.torque.x()), T(load.torque.y()), T(load.torque.z())});
    const Vec3<T> arm = core::cross(Vec3<T>{T(load.offset.x()), T(load.offset.y()), T(load.offset.z())}, f);
    for (int i = 0; i < 3; ++i) {
      force[i] += f[i];
      moment[i] += tq[i] + arm[i];
    }
  }

  const Vec3<T> acc = core::rotate(q, force);
  Vec3<T> jw{};
  for (int r = 0; r < 3; ++r) jw[r] = assembly.inertia(r, 0) * w[0] + assembly.inertia(r, 1) * w[1] + assembly.inertia(r, 2) * w[2];
  const Vec3<T> gyro = core::cross(w, jw);
  const Vec3<T> net{moment[0] - gyro[0], moment[1] - gyro[1], moment[2] - gyro[2]};
  const Quat<T> qdot = core::quat_kinematics(q_raw, w);
  const double inv_mass = 1.0 / assembly.mass;
  for (int i = 0; i < 3; ++i) {
    xdot[static_cast<std::size_t>(i)] = xs[static_cast<std::size_t>(3 + i)];
    xdot[static_cast<std::size_t>(3 + i)] = acc[static_cast<std::size_t>(i)] * inv_mass;
    xdot[static_cast<std::size_t>(10 + i)] =
        inertia_inverse(i, 0) * net[0] + inertia_inverse(i, 1) * net[1] + inertia_inverse(i, 2) * net[2];
  }
  for (int i = 0; i < 4; ++i) xdot[static_cast<std::size_t>(6 + i)] = qdot[static_cast<std::size_t>(i)];
}

bool Cluster::rhs(double t, std::span<const double> xs, std::span<double> xdot) const {
  lagged_speeds(t, speed_scratch);
  eval<double>(xs, speed_scratch, xdot);
  return true;
}

void Cluster::derivative(std::span<double> xdot) const {
  const std::span<const double> speeds = std::span<const double>(x).subspan(13);
  eval<double>(std::span<const double>(x).first(13), speeds, xdot.first(13));
  for (const ClusterVehicle& veh : vehicles) {
    if (veh.speed_offset < 0) continue;
    for (std::size_t k = 0; k < veh.rotors.size(); ++k) {
      const auto idx = static_cast<std::size_t>(veh.speed_offset) + k;
      xdot[idx] = problems::freeflyer::motor_lag_rate(veh.aero, veh.command[k], x[idx]);
    }
  }
}

namespace {

/// The cluster's right-hand side as a VectorFunction of x alone (nu = 0), for the AD drivers.
class ClusterFunction : public core::FunctionBase<ClusterFunction> {
 public:
  ClusterFunction(const Cluster& c, std::span<const double> speeds) : c_(c), speeds_(speeds) {}
  [[nodiscard]] int nx() const override { return c_.size(); }
  [[nodiscard]] int nu() const override { return 0; }
  [[nodiscard]] int size() const override { return c_.size(); }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> /*u*/, std::span<const double> /*data*/, std::span<T> out) const {
    c_.eval<T>(x, speeds_, out);
  }

 private:
  const Cluster& c_;
  std::span<const double> speeds_;
};

}  // namespace

bool Cluster::jacobian(double t, std::span<const double> xs, Eigen::Ref<Eigen::MatrixXd> j) const {
  lagged_speeds(t, speed_scratch);
  const ClusterFunction f(*this, speed_scratch);
  const Eigen::Map<const Eigen::VectorXd> x(xs.data(), static_cast<Eigen::Index>(xs.size()));
  Eigen::VectorXd out(size());
  Eigen::MatrixXd ju(size(), 0);
  f.jacobian(x, Eigen::VectorXd(0), {}, out, j, ju);
  return true;
}

}  // namespace ocplab::sim::detail
