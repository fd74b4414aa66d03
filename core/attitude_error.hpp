#pragma once
// The three attitude errors compared in the thesis's Appendix A.2, and the
// residual forms in which they (and the unbounded log map) enter the NMPC's
// least-squares cost (core/costs.hpp, controller.attitude_error, docs/attitude.md).
#include <algorithm>
#include <cmath>

#include "core/quaternion.hpp"

namespace ocplab::core {

/// Delta Theta, eq. 5.32: the vector part of the error quaternion q_ref^* (x) q,
/// written out component by component as in the thesis.  Zero iff q = +-q_ref;
/// its norm is |sin(angle/2)|, bounded by 1, and it is continuous everywhere.
template <class T>
Vec3<T> attitude_error_dtheta(const Quat<T>& q, const Quat<double>& qr) {
  return {qr[0] * q[1] + qr[3] * q[2] - qr[2] * q[3] - qr[1] * q[0],
          -qr[3] * q[1] + qr[0] * q[2] + qr[1] * q[3] - qr[2] * q[0],
          qr[2] * q[1] - qr[1] * q[2] + qr[0] * q[3] - qr[3] * q[0]};
}

/// Psi, eq. A.13: 2 - sqrt(1 + tr(R_ref^T R)), in [0, 2] (= 2 - 2|cos(angle/2)|).
inline double attitude_error_psi(const Mat3<double>& r, const Mat3<double>& r_ref) {
  double tr = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) tr += r_ref[k][i] * r[k][i];
  return 2.0 - std::sqrt(std::max(0.0, 1.0 + tr));
}

/// e_R, eq. A.14 in its correct form (Lee's geometric attitude error):
///   e_R = (R_ref^T R - R^T R_ref)^vee / (2 sqrt(1 + tr(R_ref^T R))).
/// The thesis prints the difference as (R_ref^T R - R_ref^T), which is not
/// skew-symmetric (docs/model-audit.md).  Equals Delta Theta while the error
/// angle is below 180 degrees and jumps at 180 degrees, where it is undefined;
/// there the result is the zero vector divided by zero and is reported as NaN.
inline Vec3<double> attitude_error_eR(const Mat3<double>& r, const Mat3<double>& r_ref) {
  Mat3<double> e{};  // E = R_ref^T R
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) e[i][j] += r_ref[k][i] * r[k][j];
  const double tr = e[0][0] + e[1][1] + e[2][2];
  const double den = 2.0 * std::sqrt(std::max(0.0, 1.0 + tr));
  // vee(E - E^T) = [E32 - E23, E13 - E31, E21 - E12]
  return {(e[2][1] - e[1][2]) / den, (e[0][2] - e[2][0]) / den, (e[1][0] - e[0][1]) / den};
}

/// w_e, the scalar part of q_e = q_ref^* (x) q (its vector part is Delta Theta).
template <class T>
T attitude_error_scalar(const Quat<T>& q, const Quat<double>& qr) {
  return qr[0] * q[0] + qr[1] * q[1] + qr[2] * q[2] + qr[3] * q[3];
}

/// Psi as a least-squares residual: r = sqrt(2 / (1 + |w_e|)) v_e.  On unit
/// quaternions |v_e|^2 = 1 - w_e^2, so r^T r = 2 (1 - |w_e|) = Psi (eq. A.13): the
/// cost W r^T r is W Psi, quadratic near the reference like Delta Theta's.  (r = Psi
/// would make the cost W Psi^2, quartic in the angle with no curvature at the
/// reference; r = sqrt(Psi) is not differentiable there.)  Continuous everywhere;
/// its gradient flips at 180 degrees, where |w_e| has its kink.
template <class T>
Vec3<T> attitude_error_psi_residual(const Quat<T>& q, const Quat<double>& qr) {
  using std::abs;
  using std::sqrt;
  using ad::abs;
  using ad::sqrt;
  const T k = sqrt(2.0 / (1.0 + abs(attitude_error_scalar(q, qr))));
  const Vec3<T> v = attitude_error_dtheta(q, qr);
  return {k * v[0], k * v[1], k * v[2]};
}

/// e_R (eq. A.14, corrected) written on unit quaternions: with E = R(q_e),
/// (E - E^T)^vee = 4 w_e v_e and sqrt(1 + tr E) = 2 |w_e|, so e_R = sign(w_e) v_e.
/// Sign invariant; jumps at 180 degrees (w_e = 0), where A.14 is 0/0 and this
/// form takes sign +1 (= Delta Theta).  Equal to attitude_error_eR off 180 degrees.
template <class T>
Vec3<T> attitude_error_eR_quaternion(const Quat<T>& q, const Quat<double>& qr) {
  const Vec3<T> v = attitude_error_dtheta(q, qr);
  if (ad::value_of(attitude_error_scalar(q, qr)) < 0.0) return {-v[0], -v[1], -v[2]};
  return v;
}

/// The unbounded error: the rotation vector 2 log(q_e) of the shortest rotation from
/// q_ref to q (q_e is negated when w_e < 0), so its norm is the rotation angle in
/// [0, pi] and grows linearly with it instead of saturating like sin(angle/2).  Sign
/// invariant; at exactly 180 degrees both directions are as short and the vector
/// jumps from +pi a to -pi a (w_e = 0 keeps q_e as it is).  Scale invariant in q
/// (atan2), so a predicted quaternion slightly off the unit sphere keeps its angle.
template <class T>
Vec3<T> attitude_error_log(const Quat<T>& q, const Quat<double>& qr) {
  const Vec3<T> v = attitude_error_dtheta(q, qr);
  return quat_log(Quat<T>{attitude_error_scalar(q, qr), v[0], v[1], v[2]});
}

}  // namespace ocplab::core
