#pragma once
// The three attitude errors compared in the thesis's Appendix A.2.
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

}  // namespace ocplab::core
