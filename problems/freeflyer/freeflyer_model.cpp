#include "problems/freeflyer/freeflyer_model.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {

FreeFlyerModel::FreeFlyerModel(int nu, std::vector<std::string> input_names)
    : nu_(nu), input_names_(std::move(input_names)) {
  if (nu < 1 || nu > kMaxDimension) {
    throw core::ValidationError("nu", "must be in 1.." + std::to_string(kMaxDimension) + " (got " +
                                          std::to_string(nu) + ")");
  }
  if (!input_names_.empty() && static_cast<int>(input_names_.size()) != nu) {
    throw core::ValidationError("input_names", "expected " + std::to_string(nu) + " names");
  }
}

FreeFlyerModel FreeFlyerModel::for_assembly(const RigidAssembly& assembly) {
  std::vector<std::string> names;
  for (const VehicleMount& v : assembly.vehicles) {
    for (Eigen::Index i = 0; i < v.actuation.cols(); ++i) names.push_back(v.name + ".f" + std::to_string(i + 1));
  }
  return FreeFlyerModel(assembly.num_inputs(), std::move(names));
}

std::vector<core::StateGroup> FreeFlyerModel::state_groups() const {
  using core::GroupKind;
  return {{"p", 0, 3, GroupKind::vector},
          {"v", 3, 3, GroupKind::vector},
          {"q", 6, 4, GroupKind::quaternion},
          {"w", 10, 3, GroupKind::vector}};
}

std::vector<std::string> FreeFlyerModel::state_names() const {
  return {"px", "py", "pz", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz"};
}

std::vector<std::string> FreeFlyerModel::input_names() const {
  if (!input_names_.empty()) return input_names_;
  return Model::input_names();
}

void FreeFlyerModel::validate_parameters(std::span<const double> p) const {
  Model::validate_parameters(p);
  core::require_positive("parameters.mass", p[kMass]);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> j(p.data() + kInertia);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> ji(p.data() + kInertiaInverse);
  core::require_spd("parameters.inertia", j);
  if ((ji * j - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-9) {
    throw core::ValidationError("parameters.inertia_inverse", "is not the inverse of parameters.inertia");
  }
}

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

}  // namespace

std::vector<std::vector<int>> FreeFlyerModel::analytic_jacobian_pattern() const {
  // p' = v;  v' = R(q) F / m;  q' = q (x) [0, w] / 2;  w' = J^-1 (M - w x J w).
  std::vector<std::vector<int>> rows(13);
  for (int i = 0; i < 3; ++i) rows[static_cast<std::size_t>(i)] = {3 + i};
  for (int i = 3; i < 6; ++i) rows[static_cast<std::size_t>(i)] = {6, 7, 8, 9};
  for (int i = 6; i < 10; ++i) rows[static_cast<std::size_t>(i)] = {6, 7, 8, 9, 10, 11, 12};
  for (int i = 10; i < 13; ++i) rows[static_cast<std::size_t>(i)] = {10, 11, 12};
  return rows;
}

bool FreeFlyerModel::analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x,
                                       const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p,
                                       Eigen::Ref<Eigen::VectorXd> xdot, Eigen::Ref<Eigen::MatrixXd> fx,
                                       Eigen::Ref<Eigen::MatrixXd> fu) const {
  evaluate(x, u, p, xdot);
  const double m = p[kMass];
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> j(p.data() + kInertia);
  const Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> ji(p.data() + kInertiaInverse);
  const Eigen::Map<const Eigen::MatrixXd> b(p.data() + kActuation, 6, nu_);
  const Eigen::Vector3d force = b.topRows<3>() * u;
  const double qw = x[6];
  const Eigen::Vector3d qv = x.segment<3>(7);
  const Eigen::Vector3d w = x.segment<3>(10);
  // rotate(q, F) = F + 2 qw (qv x F) + 2 qv x (qv x F), linear in F with matrix rq.
  const Eigen::Matrix3d sv = skew(qv);
  const Eigen::Matrix3d rq = Eigen::Matrix3d::Identity() + 2.0 * qw * sv + 2.0 * sv * sv;
  const Eigen::Vector3d t = qv.cross(force);
  const Eigen::Matrix3d sf = skew(force);
  fx.setZero();
  fx.block<3, 3>(0, 3).setIdentity();
  fx.block<3, 1>(3, 6) = 2.0 * t / m;
  fx.block<3, 3>(3, 7) = (-2.0 * qw * sf - 2.0 * skew(t) - 2.0 * sv * sf) / m;
  // qdot = 0.5 q (x) [0, w]: linear in q and in w.
  Eigen::Matrix4d dq;
  dq << 0.0, -w.x(), -w.y(), -w.z(),  //
      w.x(), 0.0, w.z(), -w.y(),        //
      w.y(), -w.z(), 0.0, w.x(),        //
      w.z(), w.y(), -w.x(), 0.0;
  fx.block<4, 4>(6, 6) = 0.5 * dq;
  Eigen::Matrix<double, 4, 3> dw;
  dw << -qv.x(), -qv.y(), -qv.z(),  //
      qw, -qv.z(), qv.y(),            //
      qv.z(), qw, -qv.x(),            //
      -qv.y(), qv.x(), qw;
  fx.block<4, 3>(6, 10) = 0.5 * dw;
  // wdot = J^-1 (M - w x J w): d/dw = J^-1 ([J w]x - [w]x J).
  fx.block<3, 3>(10, 10) = ji * (skew(j * w) - skew(w) * j);
  fu.setZero();
  fu.middleRows<3>(3).noalias() = (rq / m) * b.topRows<3>();
  fu.middleRows<3>(10).noalias() = ji * b.bottomRows<3>();
  return true;
}

std::vector<double> FreeFlyerModel::parameters(const RigidAssembly& assembly) const {
  return parameters(assembly.mass, assembly.inertia, assembly.actuation);
}

std::vector<double> FreeFlyerModel::parameters(double mass, const Eigen::Matrix3d& inertia,
                                               const Eigen::MatrixXd& actuation) const {
  core::require_positive("mass", mass);
  core::require_spd("inertia", inertia);
  if (actuation.rows() != 6 || actuation.cols() != nu_) {
    throw core::ValidationError("actuation", "must be 6 x " + std::to_string(nu_) + " (got " +
                                                 std::to_string(actuation.rows()) + " x " +
                                                 std::to_string(actuation.cols()) + ")");
  }
  core::require_finite("actuation", actuation);
  std::vector<double> p(static_cast<std::size_t>(np()));
  p[kMass] = mass;
  const Eigen::Matrix3d inv = inertia.inverse();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) {
      p[kInertia + 3 * r + c] = inertia(r, c);
      p[kInertiaInverse + 3 * r + c] = inv(r, c);
    }
  }
  for (int j = 0; j < nu_; ++j) {
    for (int r = 0; r < 6; ++r) p[kActuation + 6 * j + r] = actuation(r, j);
  }
  return p;
}

}  // namespace ocplab::problems::freeflyer
