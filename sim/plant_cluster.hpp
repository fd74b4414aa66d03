#pragma once
// Internal to sim/plant.cpp: one rigid cluster of the plant as a CVODE system.
//
// State layout: [p (3, world, CoM), v (3, world), q (4, [w x y z], world <- cluster
// axes), w (3, cluster axes), then for every vehicle with motor lag its rotor
// speeds in rpm].  Dynamics: pdot = v, vdot = (R F_b + F_ext) / m, qdot = 0.5 q (x) [0, w],
// wdot = J^-1 (M_b - w x J w), Omega_dot = motor lag; F_b, M_b are the rotors'
// wrench (rotor_aero.hpp) plus external loads, about the CoM in cluster axes.
//
// CVODE integrates the 13 rigid-body states only.  The motor lag is linear under a
// constant command, so the rotor speeds are its exact solution (motor_lag_speed) from
// their values at the start of the advance: the right-hand side is f(t, x13) with the
// speeds a known function of t, continuous across a command change (the speeds do
// not jump; only their rate does) and across a reversing rotor's zero crossing.
#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

#include "integrators/cvode.hpp"
#include "problems/freeflyer/assembly.hpp"
#include "core/function.hpp"
#include "problems/freeflyer/rotor_aero.hpp"

namespace ocplab::sim::detail {

using State13 = Eigen::Matrix<double, 13, 1>;

struct ClusterVehicle {
  int body = -1;  // index into the plant's bodies
  std::vector<problems::freeflyer::MountedRotor> rotors;  // cluster axes, about the cluster CoM
  problems::freeflyer::RotorAero aero;
  std::vector<double> command;  // clamped commands [rpm]; the speeds themselves without motor lag
  int speed_offset = -1;        // first rotor-speed state, -1 without motor lag
};

/// External force and torque on one member, applied at its CoM (world axes).
struct ClusterLoad {
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // member CoM about the cluster CoM, cluster axes
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // [N], world
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // [N m], world
};

struct Cluster final : integrators::OdeSystem {
  std::vector<int> members;                      // plant body indices; assembly.bodies[k] is members[k]
  problems::freeflyer::RigidAssembly assembly;   // bodies about the cluster CoM, cluster axes
  Eigen::Matrix3d inertia_inverse = Eigen::Matrix3d::Identity();
  std::vector<ClusterVehicle> vehicles;          // in assembly.vehicles order
  std::vector<ClusterLoad> loads;                // only members with a non-zero load
  std::vector<double> x;                         // current state (layout above)
  std::unique_ptr<integrators::Cvode> cvode;     // integrates *this; built by init()
  bool needs_reset = true;                       // reset CVODE before the next advance
  integrators::CvodeStats counted{};             // CVODE's counters already added to the plant's
  double segment_t0 = 0.0;                       // the start of the current advance
  std::vector<double> segment_speed;             // x's rotor speeds at segment_t0 (size x.size() - 13)
  mutable std::vector<double> speed_scratch;     // the rotor speeds at an rhs() time

  /// Sets x from the 13-state and the vehicles' rotor speeds, builds CVODE.
  /// speeds[v] are vehicle v's initial rotor speeds (used with motor lag only).
  void init(const State13& x13, const std::vector<std::vector<double>>& speeds,
            const integrators::CvodeOptions& options);

  /// CVODE's system: the 13 rigid-body states.
  [[nodiscard]] int size() const override { return 13; }
  /// The rigid-body part of x (what CVODE integrates).
  [[nodiscard]] std::span<double> rigid_state() { return std::span<double>(x).first(13); }
  /// An advance starts at t from x: the rotor speeds' closed form starts from x's.
  void begin_segment(double t);
  /// x's rotor speeds at t (>= segment_t0) into out (size x.size() - 13).
  void lagged_speeds(double t, std::span<double> out) const;
  /// The reversing rotors of the segment that have passed zero by t.
  [[nodiscard]] int zero_crossings(double t) const;
  bool rhs(double t, std::span<const double> xs, std::span<double> xdot) const override;
  /// f at the current state x (the rotor speeds' rates included, size x.size()): what an observer sees.
  void derivative(std::span<double> xdot) const;
  /// df/dx13 by forward-mode AD of eval() (CVODE's Newton iterations use it).
  bool jacobian(double t, std::span<const double> xs, Eigen::Ref<Eigen::MatrixXd> j) const override;
  /// The rigid-body right-hand side (13) for any scalar type (double or an ad::Dual),
  /// at the lagged vehicles' rotor speeds `speeds` (layout of x's speed part).
  template <class T>
  void eval(std::span<const T> xs, std::span<const double> speeds, std::span<T> xdot) const;

  static constexpr std::size_t kMaxRotors = 64;  // per vehicle

  /// Rotor speeds [rpm] of vehicle v in state xs.
  [[nodiscard]] std::span<const double> speeds(std::span<const double> xs, int v) const;
  /// The rotors' wrench of vehicle v at state xs (cluster axes, about the CoM).
  [[nodiscard]] problems::freeflyer::RotorWrench rotor_wrench(std::span<const double> xs, int v) const;
  [[nodiscard]] State13 state13() const { return Eigen::Map<const State13>(x.data()); }
};

}  // namespace ocplab::sim::detail
