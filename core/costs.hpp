#pragma once
// Stage functions for the OCP: tracking residuals and the sphere-obstacle
// constraint, written against a model's named state groups so that they serve
// every model.
#include <memory>
#include <string>
#include <vector>

#include "core/attitude_error.hpp"
#include "core/function.hpp"
#include "core/model.hpp"
#include "core/ocp.hpp"

namespace ocplab::core {

/// How a quaternion group enters a residual.
enum class AttitudeResidual {
  raw,     // the 4 components q - q_ref (ALTRO's LQR cost as in the thesis, eq. 5.36)
  dtheta,  // Delta Theta (eq. 5.32): the vector part of q_ref^* (x) q (3 components)
  // The alternatives of the thesis's Appendix A and an unbounded one (docs/attitude.md),
  // all 3 components of q_e = q_ref^* (x) q = [w_e, v_e] (core/attitude_error.hpp):
  psi,     // sqrt(2 / (1 + |w_e|)) v_e, whose squared norm is Psi (eq. A.13) on unit quaternions
  e_R,     // sign(w_e) v_e: e_R (eq. A.14, corrected) on unit quaternions
  log,     // the rotation vector 2 log(q_e) of the shortest rotation (angle in [0, pi])
};

/// True for the residuals that are nonlinear in q (psi, e_R, log): their Jacobian
/// and Gauss-Newton blocks are formed from a 3 x 4 AD block.
constexpr bool nonlinear_attitude(AttitudeResidual a) {
  return a == AttitudeResidual::psi || a == AttitudeResidual::e_R || a == AttitudeResidual::log;
}

/// The 3-component attitude residual `a` (not raw) of q against q_ref.
template <class T>
Vec3<T> attitude_residual(AttitudeResidual a, const Quat<T>& q, const Quat<double>& qr) {
  switch (a) {
    case AttitudeResidual::psi:
      return attitude_error_psi_residual(q, qr);
    case AttitudeResidual::e_R:
      return attitude_error_eR_quaternion(q, qr);
    case AttitudeResidual::log:
      return attitude_error_log(q, qr);
    default:
      return attitude_error_dtheta(q, qr);
  }
}

/// One block of a tracking residual: a state group (by name) or the input ("u").
struct ResidualSegment {
  std::string group;  // a state group name, or "u" for the whole input
  double weight = 1.0;
  AttitudeResidual attitude = AttitudeResidual::dtheta;  // for quaternion groups
};

/// r = [x_g (-) x_ref_g for each segment; u - u_ref]: vector groups subtract,
/// quaternion groups use `attitude` (raw: 4 rows, the others 3), angle groups wrap
/// the difference to (-pi, pi].
class TrackingResidual : public FunctionBase<TrackingResidual> {
 public:
  TrackingResidual(const Model& model, const std::vector<ResidualSegment>& segments);

  [[nodiscard]] int nx() const override { return nx_; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int size() const override { return size_; }
  /// The diagonal weights matching the residual layout (segment weight repeated).
  [[nodiscard]] Eigen::VectorXd weights() const;
  /// Delta Theta is linear in q for a fixed q_ref and the wrapped angle has slope 1:
  /// their rows are written directly; the nonlinear attitude residuals (psi, e_R,
  /// log) by a 3 x 4 forward-mode AD block of their own rows.
  bool analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out,
                         Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju) const override;
  /// Every row depends on one segment (a state group or the input): the Gauss-Newton
  /// blocks are diagonal per segment (4 x 4 for a 3-row attitude residual), hux gets nothing.
  bool accumulate_gauss_newton(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                               std::span<const double> data, const Eigen::Ref<const Eigen::VectorXd>& w,
                               bool with_input, Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> hxx,
                               Eigen::Ref<Eigen::MatrixXd> hux, Eigen::Ref<Eigen::MatrixXd> huu,
                               Eigen::Ref<Eigen::VectorXd> gx, Eigen::Ref<Eigen::VectorXd> gu) const override;

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> ref, std::span<T> r) const {
    using std::atan2;
    using std::cos;
    using std::sin;
    using ad::atan2;
    using ad::cos;
    using ad::sin;
    int row = 0;
    for (const Block& b : blocks_) {
      if (b.input) {
        for (int i = 0; i < nu_; ++i) r[row++] = u[i] - ref[nx_ + i];
      } else if (b.kind == GroupKind::quaternion && b.attitude != AttitudeResidual::raw) {
        const Quat<T> q{x[b.offset], x[b.offset + 1], x[b.offset + 2], x[b.offset + 3]};
        const Quat<double> qr{ref[b.offset], ref[b.offset + 1], ref[b.offset + 2], ref[b.offset + 3]};
        const Vec3<T> e = attitude_residual(b.attitude, q, qr);
        for (int i = 0; i < 3; ++i) r[row++] = e[i];
      } else if (b.kind == GroupKind::angle) {
        const T d = x[b.offset] - ref[b.offset];
        r[row++] = atan2(sin(d), cos(d));
      } else {
        for (int i = 0; i < b.size; ++i) r[row++] = x[b.offset + i] - ref[b.offset + i];
      }
    }
  }

 private:
  struct Block {
    bool input = false;
    int offset = 0;
    int size = 0;
    GroupKind kind = GroupKind::vector;
    AttitudeResidual attitude = AttitudeResidual::dtheta;
    double weight = 1.0;
    int rows = 0;
  };
  int nx_;
  int nu_;
  int size_ = 0;
  std::vector<Block> blocks_;
};

/// g = R^2 - ||p - c||^2 <= 0 on a position group of size 2 or 3 (the center's
/// first components are used for a 2-D position group).  A moving obstacle reads
/// its center from the stage data at `data_row` (3 rows) and whether it exists
/// from the row after them; where it does not, g = -R^2 (inactive, no gradient).
class SphereObstacleConstraint : public FunctionBase<SphereObstacleConstraint> {
 public:
  SphereObstacleConstraint(const Model& model, const std::string& position_group, const SphereObstacle& obstacle,
                           int data_row = -1);
  [[nodiscard]] int nx() const override { return nx_; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int size() const override { return 1; }
  /// dg/dp = -2 (p - c), nothing else (written directly: by AD it cost the formation's
  /// closed loop a sixth of its time).
  bool analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out,
                         Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju) const override;

  template <class T>
  void eval(std::span<const T> x, std::span<const T> /*u*/, std::span<const double> data, std::span<T> g) const {
    const double* c = center_.data();
    if (data_row_ >= 0) {
      if (!(data[static_cast<std::size_t>(data_row_) + 3] > 0.5)) {
        g[0] = T(-radius2_);
        return;
      }
      c = data.data() + data_row_;
    }
    T d2 = T(0.0);
    for (int i = 0; i < dim_; ++i) {
      const T d = x[offset_ + i] - c[i];
      d2 += d * d;
    }
    g[0] = radius2_ - d2;
  }

 private:
  int nx_;
  int nu_;
  int offset_;
  int dim_;
  Eigen::Vector3d center_;
  double radius2_;
  int data_row_ = -1;
};

/// The cost term r^T W r of a TrackingResidual over `segments` (state groups by
/// name, "u" for the input), W its weights().  A model's own cost builders
/// supply the group names (e.g. problems/freeflyer/costs.hpp).
CostTerm tracking_cost(const Model& model, const std::string& name, const std::vector<ResidualSegment>& segments);

}  // namespace ocplab::core
