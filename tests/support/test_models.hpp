#pragma once
// Small models for unit tests of core and integrators.
#include "core/model.hpp"
#include "core/quaternion.hpp"

namespace ocplab::testing {

/// A spinning top with a drifting nonlinear scalar:
/// x = [q (4), w (3), s], u = [torque (3), a]; p = [Jx, Jy, Jz, c].
/// qdot = 0.5 q (x) w, J wdot = tau - w x J w, sdot = c sin(s) w_x + a s^2.
class TopModel : public core::ModelBase<TopModel> {
 public:
  std::string name() const override { return "top"; }
  int nx() const override { return 8; }
  int nu() const override { return 4; }
  int np() const override { return 4; }
  std::vector<core::StateGroup> state_groups() const override {
    return {{"q", 0, 4, core::GroupKind::quaternion}, {"w", 4, 3, core::GroupKind::vector},
            {"s", 7, 1, core::GroupKind::vector}};
  }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    using std::sin;
    using ad::sin;
    const core::Quat<T> q{x[0], x[1], x[2], x[3]};
    const core::Vec3<T> w{x[4], x[5], x[6]};
    const core::Quat<T> qd = core::quat_kinematics(q, w);
    for (int i = 0; i < 4; ++i) xdot[i] = qd[i];
    const core::Vec3<T> jw{p[0] * w[0], p[1] * w[1], p[2] * w[2]};
    const core::Vec3<T> g = core::cross(w, jw);
    for (int i = 0; i < 3; ++i) xdot[4 + i] = (u[i] - g[i]) / p[i];
    xdot[7] = p[3] * sin(x[7]) * w[0] + u[3] * x[7] * x[7];
  }
};

/// xdot = A x + B u with constant A, B given as parameters (row-major A then B):
/// nx = 2, nu = 1.  Used for exact-solution integrator tests.
class LinearModel : public core::ModelBase<LinearModel> {
 public:
  std::string name() const override { return "linear"; }
  int nx() const override { return 2; }
  int nu() const override { return 1; }
  int np() const override { return 6; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    xdot[0] = p[0] * x[0] + p[1] * x[1] + p[4] * u[0];
    xdot[1] = p[2] * x[0] + p[3] * x[1] + p[5] * u[0];
  }
};

/// p' = v, v' = a (nx 2, nu 1): RK4 and Hermite-Simpson are exact for piecewise
/// constant a.
class DoubleIntegrator : public core::ModelBase<DoubleIntegrator> {
 public:
  std::string name() const override { return "double_integrator"; }
  int nx() const override { return 2; }
  int nu() const override { return 1; }
  int np() const override { return 0; }
  std::vector<core::StateGroup> state_groups() const override {
    return {{"p", 0, 1, core::GroupKind::vector}, {"v", 1, 1, core::GroupKind::vector}};
  }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*p*/, std::span<T> xdot) const {
    xdot[0] = x[1];
    xdot[1] = u[0];
  }
};

}  // namespace ocplab::testing
