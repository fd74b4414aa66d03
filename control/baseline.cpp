#include "control/baseline.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/manifold.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"

namespace ocplab::control {
namespace {

using FreeFlyer = problems::freeflyer::FreeFlyerModel;

Eigen::Quaterniond quat_at(const Eigen::Ref<const Eigen::VectorXd>& x) {
  return Eigen::Quaterniond(x[6], x[7], x[8], x[9]).normalized();
}

/// The rotation vector of a unit quaternion (angle in [0, pi]).
Eigen::Vector3d log_map(Eigen::Quaterniond q) {
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return (2.0 * std::atan2(s, q.w()) / s) * q.vec();
}

Eigen::Matrix3d hat(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& m) { return {m(2, 1), m(0, 2), m(1, 0)}; }

/// [f; m] (by coefficient: a comma initializer of 3-vector products trips GCC 12's -Warray-bounds under AVX).
Eigen::Matrix<double, 6, 1> stack(const Eigen::Vector3d& f, const Eigen::Vector3d& m) {
  Eigen::Matrix<double, 6, 1> out;
  for (int i = 0; i < 3; ++i) {
    out[i] = f[i];
    out[3 + i] = m[i];
  }
  return out;
}

/// The largest a in [0, 1] with lo <= base + a d <= hi (base inside the bounds).
double largest_scale(const Eigen::VectorXd& base, const Eigen::VectorXd& d, const Eigen::VectorXd& lo,
                     const Eigen::VectorXd& hi) {
  double a = 1.0;
  for (Eigen::Index i = 0; i < d.size(); ++i) {
    if (d[i] > 0.0) a = std::min(a, (hi[i] - base[i]) / d[i]);
    if (d[i] < 0.0) a = std::min(a, (lo[i] - base[i]) / d[i]);
  }
  return std::max(a, 0.0);
}

}  // namespace

const char* to_string(BaselineKind kind) {
  switch (kind) {
    case BaselineKind::pid: return "pid";
    case BaselineKind::geometric: return "geometric";
    case BaselineKind::lqr: return "lqr";
  }
  return "?";
}

void zoh_discretize(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double ts, Eigen::MatrixXd& Ad,
                    Eigen::MatrixXd& Bd) {
  const Eigen::Index n = A.rows(), m = B.cols();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n + m, n + m);
  M.topLeftCorner(n, n) = A * ts;
  M.topRightCorner(n, m) = B * ts;
  // Scaling and squaring with a Taylor series: ||M / 2^s|| <= 1/2, 20 terms (error < 1e-25 relative).
  const double norm = M.cwiseAbs().rowwise().sum().maxCoeff();
  int s = 0;
  while (norm / std::ldexp(1.0, s) > 0.5) ++s;
  const Eigen::MatrixXd X = M / std::ldexp(1.0, s);
  Eigen::MatrixXd E = Eigen::MatrixXd::Identity(n + m, n + m);
  Eigen::MatrixXd term = Eigen::MatrixXd::Identity(n + m, n + m);
  for (int k = 1; k <= 20; ++k) {
    term = term * X / static_cast<double>(k);
    E += term;
  }
  for (int i = 0; i < s; ++i) E = E * E;
  Ad = E.topLeftCorner(n, n);
  Bd = E.topRightCorner(n, m);
}

Eigen::MatrixXd dlqr(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, const Eigen::MatrixXd& Q,
                     const Eigen::MatrixXd& R, const std::string& field, Eigen::MatrixXd* P) {
  const Eigen::Index n = A.rows();
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  // Structured doubling (Chu, Fan, Lin 2005): A_k -> 0, H_k -> the stabilizing solution, quadratically.
  Eigen::MatrixXd a = A, g = B * R.ldlt().solve(B.transpose()), h = Q;
  bool converged = false;
  for (int k = 0; k < 100 && !converged; ++k) {
    const Eigen::PartialPivLU<Eigen::MatrixXd> w(I + g * h);
    const Eigen::MatrixXd wa = w.solve(a), wg = w.solve(g);
    const Eigen::MatrixXd h_next = h + a.transpose() * h * wa;
    g = g + a * wg * a.transpose();
    a = a * wa;
    converged = (h_next - h).norm() <= 1e-13 * std::max(1.0, h_next.norm());
    h = 0.5 * (h_next + h_next.transpose());
    if (!h.allFinite()) break;
  }
  if (!converged) throw core::ValidationError(field, "the Riccati equation (DARE) did not converge: is (A, B) stabilizable?");
  const Eigen::MatrixXd S = R + B.transpose() * h * B;
  const Eigen::MatrixXd K = S.ldlt().solve(B.transpose() * h * A);
  const Eigen::MatrixXd residual = A.transpose() * h * A - A.transpose() * h * B * K + Q - h;
  if (!(residual.norm() <= 1e-8 * std::max(1.0, h.norm()))) {
    throw core::ValidationError(field, "the Riccati solution's residual is " + core::format_number(residual.norm()));
  }
  const double radius = Eigen::EigenSolver<Eigen::MatrixXd>(A - B * K, false).eigenvalues().cwiseAbs().maxCoeff();
  if (!(radius < 1.0)) {
    throw core::ValidationError(field, "the LQR closed loop is not stable (spectral radius " + core::format_number(radius) + ")");
  }
  if (P != nullptr) *P = h;
  return K;
}

Allocation allocate(const Eigen::MatrixXd& pinv, const Eigen::Matrix<double, 6, 1>& wrench, const Eigen::VectorXd& lo,
                    const Eigen::VectorXd& hi, Eigen::Ref<Eigen::VectorXd> u) {
  Allocation a;
  if ((lo.array() > 0.0).any() || (hi.array() < 0.0).any()) {
    // Zero is not a feasible command: no scaling toward it, clamp the minimum-norm forces.
    u = (pinv * wrench).cwiseMax(lo).cwiseMin(hi);
    a.clamped = true;
    return a;
  }
  Eigen::Matrix<double, 6, 1> part = Eigen::Matrix<double, 6, 1>::Zero();
  part.tail<3>() = wrench.tail<3>();
  const Eigen::VectorXd u_m = pinv * part;
  part.setZero();
  part.head<3>() = wrench.head<3>();
  const Eigen::VectorXd u_f = pinv * part;
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(u_m.size());
  a.moment_scale = largest_scale(zero, u_m, lo, hi);
  const Eigen::VectorXd base = a.moment_scale * u_m;
  a.force_scale = largest_scale(base, u_f, lo, hi);
  u = base + a.force_scale * u_f;
  return a;
}

BaselineController::BaselineController(const core::Ocp& ocp, const BaselineOptions& options) : options_(options) {
  const core::Model& model = ocp.model();
  if (model.name() != "freeflyer" || model.nx() != FreeFlyer::kNx || model.np() != FreeFlyer::kActuation + 6 * model.nu()) {
    throw core::ValidationError("controller.scheme", std::string(to_string(options.kind)) +
                                                         " is a free-flyer baseline; the model is '" + model.name() +
                                                         "' (use rti, sqp or an NLP backend)");
  }
  if (ocp.horizon() < 1) throw core::ValidationError("controller.N", "a baseline needs the control period (N >= 1)");
  ts_ = ocp.time_steps().front();
  nu_ = model.nu();
  du_ = Eigen::VectorXd::Zero(nu_);
  set_parameters(ocp);
}

void BaselineController::set_parameters(const core::Ocp& ocp) {
  const std::span<const double> p = ocp.parameters();
  mass_ = p[FreeFlyer::kMass];
  J_ = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.data() + FreeFlyer::kInertia);
  J_inv_ = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(p.data() + FreeFlyer::kInertiaInverse);
  B_ = Eigen::Map<const Eigen::MatrixXd>(p.data() + FreeFlyer::kActuation, 6, nu_);
  const Eigen::Matrix<double, 6, 6> bbt = B_ * B_.transpose();
  const Eigen::FullPivLU<Eigen::Matrix<double, 6, 6>> lu(bbt);
  if (lu.rank() < 6) {
    throw core::ValidationError("controller.scheme", std::string(to_string(options_.kind)) +
                                                         ": the actuation matrix has rank " + std::to_string(lu.rank()) +
                                                         " < 6 (the baselines need a fully actuated vehicle)");
  }
  pinv_ = B_.transpose() * lu.inverse();
  if (options_.kind != BaselineKind::lqr) return;
  // The model linearized about hover (identity attitude, at rest, zero input), in the tangent space.
  const core::Model& model = ocp.model();
  Eigen::VectorXd x = Eigen::VectorXd::Zero(FreeFlyer::kNx);
  x[6] = 1.0;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(nu_);
  Eigen::VectorXd xdot(FreeFlyer::kNx);
  Eigen::MatrixXd fx(FreeFlyer::kNx, FreeFlyer::kNx), fu(FreeFlyer::kNx, nu_);
  model.jacobian(x, u, p, xdot, fx, fu);
  const core::TangentSpace tangent(model);
  const int ndx = tangent.ndx();
  Eigen::MatrixXd fxe(FreeFlyer::kNx, ndx), A(ndx, ndx), B(ndx, nu_);
  tangent.right_basis(fx, x, fxe);
  tangent.left_pseudo_inverse(fxe, x, A);
  tangent.left_pseudo_inverse(fu, x, B);
  Eigen::MatrixXd Ad, Bd;
  zoh_discretize(A, B, ts_, Ad, Bd);
  const BaselineGains& g = options_.gains;
  Eigen::VectorXd q(ndx);
  q << Eigen::Vector3d::Constant(g.lqr_q_p), Eigen::Vector3d::Constant(g.lqr_q_v), Eigen::Vector3d::Constant(g.lqr_q_att),
      Eigen::Vector3d::Constant(g.lqr_q_w);
  const Eigen::MatrixXd R = g.lqr_r * Eigen::MatrixXd::Identity(nu_, nu_);
  K_ = dlqr(Ad, Bd, q.asDiagonal().toDenseMatrix(), R, "controller.lqr");
}

void BaselineController::reset() {
  i_p_.setZero();
  i_w_.setZero();
}

BaselineController::Vec6 BaselineController::pid_wrench(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                        const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                                                        const Vec6& wrench_ref) {
  const BaselineGains& g = options_.gains;
  const Eigen::Quaterniond q = quat_at(x), q_ref = quat_at(x_ref);
  const Eigen::Matrix3d R = q.toRotationMatrix(), R_ref = q_ref.toRotationMatrix();
  const Eigen::Vector3d e_p = x_ref.head<3>() - x.head<3>();
  const Eigen::Vector3d e_v = x_ref.segment<3>(3) - x.segment<3>(3);
  const Eigen::Vector3d w = x.tail<3>(), w_ref = x_ref.tail<3>();
  // Position loop (world): the plan's acceleration, PID on the position error.
  const Eigen::Vector3d a = R_ref * wrench_ref.head<3>() / mass_ + g.pid_kp * e_p + g.pid_kd * e_v + g.pid_ki * i_p_;
  // Attitude loop: a body-rate command; rate loop: an angular acceleration.
  const Eigen::Matrix3d R_rel = R.transpose() * R_ref;
  const Eigen::Vector3d w_cmd = R_rel * w_ref + g.pid_k_att * log_map(q.conjugate() * q_ref);
  const Eigen::Vector3d alpha_ref = J_inv_ * (wrench_ref.tail<3>() - w_ref.cross(J_ * w_ref));
  const Eigen::Vector3d e_w = w_cmd - w;
  const Eigen::Vector3d alpha = R_rel * alpha_ref + g.pid_k_rate * e_w + g.pid_ki_rate * i_w_;
  const Eigen::Vector3d force = mass_ * (R.transpose() * a);
  const Eigen::Vector3d moment = J_ * alpha + w.cross(J_ * w);
  // The integrators advance after the allocation (anti-windup): keep the errors.
  pending_p_ = e_p;
  pending_w_ = e_w;
  return stack(force, moment);
}

BaselineController::Vec6 BaselineController::geometric_wrench(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                              const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                                                              const Vec6& w_ref) const {
  const BaselineGains& g = options_.gains;
  const Eigen::Matrix3d R = quat_at(x).toRotationMatrix(), Rd = quat_at(x_ref).toRotationMatrix();
  const Eigen::Vector3d e_x = x.head<3>() - x_ref.head<3>();
  const Eigen::Vector3d e_v = x.segment<3>(3) - x_ref.segment<3>(3);
  const Eigen::Vector3d a_d = Rd * w_ref.head<3>() / mass_;
  const Eigen::Vector3d force = mass_ * (-g.geo_kx * e_x - g.geo_kv * e_v + a_d);
  const Eigen::Vector3d w = x.tail<3>(), wd = x_ref.tail<3>();
  const Eigen::Vector3d wd_dot = J_inv_ * (w_ref.tail<3>() - wd.cross(J_ * wd));
  const Eigen::Vector3d e_R = 0.5 * vee(Rd.transpose() * R - R.transpose() * Rd);
  const Eigen::Matrix3d RtRd = R.transpose() * Rd;
  const Eigen::Vector3d e_w = w - RtRd * wd;
  const Eigen::Vector3d moment = J_ * (-g.geo_kr * e_R - g.geo_kw * e_w) + w.cross(J_ * w) -
                                 J_ * (hat(w) * RtRd * wd - RtRd * wd_dot);
  const Eigen::Vector3d body_force = R.transpose() * force;
  return stack(body_force, moment);
}

BaselineController::Vec6 BaselineController::lqr_wrench(const Eigen::Ref<const Eigen::VectorXd>& x,
                                                        const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                                                        const Eigen::Ref<const Eigen::VectorXd>& u_ref) {
  const Eigen::Quaterniond q = quat_at(x), q_ref = quat_at(x_ref);
  const Eigen::Matrix3d R = q.toRotationMatrix(), R_ref = q_ref.toRotationMatrix();
  // The tangent-space error in the reference's body axes (the linearization's frame).
  const Eigen::Vector3d dp = x.head<3>() - x_ref.head<3>(), dv = x.segment<3>(3) - x_ref.segment<3>(3);
  const Eigen::Vector3d w_ref_body = R.transpose() * (R_ref * x_ref.tail<3>());
  const Eigen::Vector3d e_p = R_ref.transpose() * dp, e_v = R_ref.transpose() * dv;
  const Eigen::Vector3d e_att = log_map(q_ref.conjugate() * q), e_w = x.tail<3>() - w_ref_body;
  Eigen::Matrix<double, 12, 1> e;
  for (int i = 0; i < 3; ++i) {
    e[i] = e_p[i];
    e[3 + i] = e_v[i];
    e[6 + i] = e_att[i];
    e[9 + i] = e_w[i];
  }
  du_.noalias() = -K_ * e;
  du_ += u_ref;
  return B_ * du_;
}

void BaselineController::compute(const Eigen::Ref<const Eigen::VectorXd>& x,
                                 const Eigen::Ref<const Eigen::VectorXd>& x_ref,
                                 const Eigen::Ref<const Eigen::VectorXd>& u_ref, const Eigen::VectorXd& lo,
                                 const Eigen::VectorXd& hi, Eigen::Ref<Eigen::VectorXd> u) {
  const Vec6 w_ref = B_ * u_ref;
  Vec6 wrench;
  switch (options_.kind) {
    case BaselineKind::pid: wrench = pid_wrench(x, x_ref, w_ref); break;
    case BaselineKind::geometric: wrench = geometric_wrench(x, x_ref, w_ref); break;
    case BaselineKind::lqr: wrench = lqr_wrench(x, x_ref, u_ref); break;
  }
  last_ = allocate(pinv_, wrench, lo, hi, u);
  if (options_.kind == BaselineKind::pid && !last_.saturated()) {
    const double limit = options_.gains.pid_i_limit;
    i_p_ = (i_p_ + ts_ * pending_p_).cwiseMax(-limit).cwiseMin(limit);
    i_w_ += ts_ * pending_w_;
  }
}

}  // namespace ocplab::control
