#include "core/costs.hpp"

#include "core/validation.hpp"

namespace ocplab::core {

TrackingResidual::TrackingResidual(const Model& model, const std::vector<ResidualSegment>& segments)
    : nx_(model.nx()), nu_(model.nu()) {
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const ResidualSegment& s = segments[i];
    require_nonnegative("residual.segments[" + std::to_string(i) + "].weight", s.weight);
    Block b;
    b.weight = s.weight;
    b.attitude = s.attitude;
    if (s.group == "u") {
      b.input = true;
      b.rows = nu_;
    } else {
      const StateGroup g = model.group(s.group);
      b.offset = g.offset;
      b.size = g.size;
      b.kind = g.kind;
      b.rows = g.kind == GroupKind::quaternion && s.attitude != AttitudeResidual::raw ? 3
               : g.kind == GroupKind::angle                                              ? 1
                                                                                         : g.size;
    }
    size_ += b.rows;
    blocks_.push_back(b);
  }
}

namespace {
// attitude_error_dtheta(q, qr) = M(qr) q: the rows of M from qr = [w, a, c, d].
void dtheta_matrix(const double* qr, double m[3][4]) {
  const double w = qr[0], a = qr[1], c = qr[2], d = qr[3];
  const double rows[3][4] = {{-a, w, d, -c}, {-c, -d, w, a}, {-d, c, -a, w}};
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k) m[i][k] = rows[i][k];
}

/// The 3 x 4 Jacobian of a 3-row attitude residual in the quaternion's components:
/// Delta Theta's constant matrix, the nonlinear ones by forward-mode AD on 4 directions.
void attitude_rows(AttitudeResidual a, const double* q, const double* qr, double m[3][4]) {
  if (!nonlinear_attitude(a)) {
    dtheta_matrix(qr, m);
    return;
  }
  using D4 = ad::Dual<double, 4>;
  const Quat<D4> qd{D4(q[0], 0), D4(q[1], 1), D4(q[2], 2), D4(q[3], 3)};
  const Vec3<D4> e = attitude_residual(a, qd, Quat<double>{qr[0], qr[1], qr[2], qr[3]});
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 4; ++k) m[i][k] = e[i].d[k];
}
}  // namespace

bool TrackingResidual::accumulate_gauss_newton(const Eigen::Ref<const Eigen::VectorXd>& x,
                                               const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> data,
                                               const Eigen::Ref<const Eigen::VectorXd>& w, bool with_input,
                                               Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> hxx,
                                               Eigen::Ref<Eigen::MatrixXd> /*hux*/, Eigen::Ref<Eigen::MatrixXd> huu,
                                               Eigen::Ref<Eigen::VectorXd> gx, Eigen::Ref<Eigen::VectorXd> gu) const {
  evaluate(x, u, data, out);
  int row = 0;
  for (const Block& b : blocks_) {
    if (b.input) {
      if (with_input) {
        for (int i = 0; i < nu_; ++i) {
          huu(i, i) += 2.0 * w[row + i];
          gu[i] += 2.0 * w[row + i] * out[row + i];
        }
      }
      row += nu_;
    } else if (b.kind == GroupKind::quaternion && b.attitude != AttitudeResidual::raw) {
      double m[3][4];
      attitude_rows(b.attitude, x.data() + b.offset, data.data() + b.offset, m);
      for (int i = 0; i < 3; ++i) {
        const double wi = 2.0 * w[row + i];
        for (int k = 0; k < 4; ++k) {
          gx[b.offset + k] += wi * m[i][k] * out[row + i];
          for (int l = 0; l < 4; ++l) hxx(b.offset + k, b.offset + l) += wi * m[i][k] * m[i][l];
        }
      }
      row += 3;
    } else {
      // A vector group, raw quaternion components or a wrapped angle (slope 1): identity rows.
      for (int i = 0; i < b.rows; ++i) {
        hxx(b.offset + i, b.offset + i) += 2.0 * w[row + i];
        gx[b.offset + i] += 2.0 * w[row + i] * out[row + i];
      }
      row += b.rows;
    }
  }
  return true;
}

bool TrackingResidual::analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                                         const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> data,
                                         Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> jx,
                                         Eigen::Ref<Eigen::MatrixXd> ju) const {
  evaluate(x, u, data, out);
  jx.setZero();
  ju.setZero();
  int row = 0;
  for (const Block& b : blocks_) {
    if (b.input) {
      for (int i = 0; i < nu_; ++i) ju(row++, i) = 1.0;
    } else if (b.kind == GroupKind::quaternion && b.attitude != AttitudeResidual::raw) {
      double m[3][4];
      attitude_rows(b.attitude, x.data() + b.offset, data.data() + b.offset, m);
      for (int i = 0; i < 3; ++i, ++row)
        for (int k = 0; k < 4; ++k) jx(row, b.offset + k) = m[i][k];
    } else if (b.kind == GroupKind::angle) {
      jx(row++, b.offset) = 1.0;  // d/dx atan2(sin d, cos d) = 1 (off the wrap point)
    } else {
      for (int i = 0; i < b.size; ++i) jx(row++, b.offset + i) = 1.0;  // vector or raw quaternion components
    }
  }
  return true;
}

Eigen::VectorXd TrackingResidual::weights() const {
  Eigen::VectorXd w(size_);
  int row = 0;
  for (const Block& b : blocks_) {
    w.segment(row, b.rows).setConstant(b.weight);
    row += b.rows;
  }
  return w;
}

SphereObstacleConstraint::SphereObstacleConstraint(const Model& model, const std::string& position_group,
                                                   const SphereObstacle& obstacle, int data_row)
    : nx_(model.nx()), nu_(model.nu()), center_(obstacle.center), data_row_(data_row) {
  const StateGroup g = model.group(position_group);
  if (g.kind != GroupKind::vector || g.size < 2 || g.size > 3) {
    throw ValidationError("obstacle", "state group '" + position_group + "' is not a 2- or 3-D position");
  }
  offset_ = g.offset;
  dim_ = g.size;
  const double r = obstacle.barrier_radius();
  radius2_ = r * r;
}

bool SphereObstacleConstraint::analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                 const Eigen::Ref<const Eigen::VectorXd>& /*u*/,
                                                 std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out,
                                                 Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju) const {
  jx.setZero();
  ju.setZero();
  const double* c = center_.data();
  if (data_row_ >= 0) {
    if (!(data[static_cast<std::size_t>(data_row_) + 3] > 0.5)) {
      out[0] = -radius2_;
      return true;
    }
    c = data.data() + data_row_;
  }
  double d2 = 0.0;
  for (int i = 0; i < dim_; ++i) {
    const double d = x[offset_ + i] - c[i];
    d2 += d * d;
    jx(0, offset_ + i) = -2.0 * d;
  }
  out[0] = radius2_ - d2;
  return true;
}

CostTerm tracking_cost(const Model& model, const std::string& name, const std::vector<ResidualSegment>& segments) {
  auto residual = std::make_shared<TrackingResidual>(model, segments);
  Eigen::VectorXd w = residual->weights();
  return CostTerm{name, std::move(residual), std::move(w)};
}

}  // namespace ocplab::core
