#pragma once
// Quaternion and SO(3) utilities, written once for any scalar type T (double or
// an ad::Dual) so that models and costs differentiate through them.
//
// Convention (DESIGN.md, thesis eqs. 4.2-4.3): q = [qw, qx, qy, qz], Hamilton
// product, R(q) maps body-frame vectors to the inertial frame, angular velocity
// is expressed in the body frame, qdot = 0.5 Q(q) w = 0.5 q (x) [0, w].
// Tangent space: q (+) d = q (x) exp(d), a right (body-frame) perturbation by the
// rotation vector d; q1 (-) q2 = log(q2^* (x) q1).
#include <array>
#include <cmath>

#include "core/dual.hpp"

namespace ocplab::core {

template <class T>
using Vec3 = std::array<T, 3>;
template <class T>
using Quat = std::array<T, 4>;  // [w, x, y, z]
template <class T>
using Mat3 = std::array<std::array<T, 3>, 3>;  // row-major: m[row][col]

template <class T>
Vec3<T> cross(const Vec3<T>& a, const Vec3<T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

template <class T>
T dot(const Vec3<T>& a, const Vec3<T>& b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/// Hamilton product a (x) b.
template <class T>
Quat<T> quat_multiply(const Quat<T>& a, const Quat<T>& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
          a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
          a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

template <class T>
Quat<T> quat_conjugate(const Quat<T>& q) {
  return {q[0], -q[1], -q[2], -q[3]};
}

template <class T>
T quat_norm(const Quat<T>& q) {
  using std::sqrt;
  using ad::sqrt;
  return sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
}

template <class T>
Quat<T> quat_normalized(const Quat<T>& q) {
  const T inv = T(1.0) / quat_norm(q);
  return {q[0] * inv, q[1] * inv, q[2] * inv, q[3] * inv};
}

/// R(q), eq. 4.2 (exact for unit q).
template <class T>
Mat3<T> rotation_matrix(const Quat<T>& q) {
  const T& w = q[0];
  const T& x = q[1];
  const T& y = q[2];
  const T& z = q[3];
  Mat3<T> r;
  r[0] = {T(1.0) - 2.0 * (y * y + z * z), 2.0 * (x * y - z * w), 2.0 * (x * z + y * w)};
  r[1] = {2.0 * (x * y + z * w), T(1.0) - 2.0 * (x * x + z * z), 2.0 * (y * z - x * w)};
  r[2] = {2.0 * (x * z - y * w), 2.0 * (y * z + x * w), T(1.0) - 2.0 * (x * x + y * y)};
  return r;
}

/// Q(q), eq. 4.3, stored as 4 rows of 3 in the thesis's row order: the thesis
/// lists the scalar component last in this matrix, so row 3 is the qw-derivative.
/// kinematics() below uses it in our [w, x, y, z] layout.
template <class T>
std::array<Vec3<T>, 4> Q_matrix_thesis(const Quat<T>& q) {
  const T& w = q[0];
  const T& x = q[1];
  const T& y = q[2];
  const T& z = q[3];
  return {{{w, -z, y}, {z, w, -x}, {-y, x, w}, {-x, -y, -z}}};
}

/// qdot = 0.5 q (x) [0, w_body], in [w, x, y, z] order.
template <class T>
Quat<T> quat_kinematics(const Quat<T>& q, const Vec3<T>& w) {
  return {0.5 * (-q[1] * w[0] - q[2] * w[1] - q[3] * w[2]),
          0.5 * (q[0] * w[0] - q[3] * w[1] + q[2] * w[2]),
          0.5 * (q[3] * w[0] + q[0] * w[1] - q[1] * w[2]),
          0.5 * (-q[2] * w[0] + q[1] * w[1] + q[0] * w[2])};
}

/// R(q) v without forming R.
template <class T>
Vec3<T> rotate(const Quat<T>& q, const Vec3<T>& v) {
  const Vec3<T> u{q[1], q[2], q[3]};
  const Vec3<T> t = cross(u, v);
  const Vec3<T> t2{2.0 * t[0], 2.0 * t[1], 2.0 * t[2]};
  const Vec3<T> c = cross(u, t2);
  return {v[0] + q[0] * t2[0] + c[0], v[1] + q[0] * t2[1] + c[1], v[2] + q[0] * t2[2] + c[2]};
}

/// R(q)^T v.
template <class T>
Vec3<T> rotate_inverse(const Quat<T>& q, const Vec3<T>& v) {
  return rotate(quat_conjugate(q), v);
}

/// exp of a rotation vector d (angle |d|, axis d/|d|) as a unit quaternion.
/// A series is used near zero so that derivatives stay exact there.
template <class T>
Quat<T> quat_exp(const Vec3<T>& d) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  using ad::cos;
  using ad::sin;
  using ad::sqrt;
  const T t2 = dot(d, d);
  if (ad::value_of(t2) < 1e-12) {
    // cos(t/2) = 1 - t^2/8 + t^4/384,  sin(t/2)/t = 1/2 - t^2/48 + t^4/3840
    const T c = T(1.0) - t2 / 8.0 + t2 * t2 / 384.0;
    const T s = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
    return {c, s * d[0], s * d[1], s * d[2]};
  }
  const T t = sqrt(t2);
  const T s = sin(0.5 * t) / t;
  return {cos(0.5 * t), s * d[0], s * d[1], s * d[2]};
}

/// log of a unit quaternion: the rotation vector of angle in [0, pi] (q and -q
/// give the same result).
template <class T>
Vec3<T> quat_log(const Quat<T>& q_in) {
  using std::atan2;
  using std::sqrt;
  using ad::atan2;
  using ad::sqrt;
  const Quat<T> q = ad::value_of(q_in[0]) < 0.0 ? Quat<T>{-q_in[0], -q_in[1], -q_in[2], -q_in[3]} : q_in;
  const Vec3<T> v{q[1], q[2], q[3]};
  const T n2 = dot(v, v);
  if (ad::value_of(n2) < 1e-12) {
    // angle/sin(angle/2) ~ 2/w (1 + n^2/(3 w^2) + ...) for small vector part
    const T w = q[0];
    const T k = 2.0 / w * (T(1.0) - n2 / (3.0 * w * w));
    return {k * v[0], k * v[1], k * v[2]};
  }
  const T n = sqrt(n2);
  const T k = 2.0 * atan2(n, q[0]) / n;
  return {k * v[0], k * v[1], k * v[2]};
}

/// q (+) d = q (x) exp(d).
template <class T>
Quat<T> quat_plus(const Quat<T>& q, const Vec3<T>& d) {
  return quat_multiply(q, quat_exp(d));
}

/// q1 (-) q2 = log(q2^* (x) q1), so that q2 (+) (q1 (-) q2) = q1.
template <class T>
Vec3<T> quat_minus(const Quat<T>& q1, const Quat<T>& q2) {
  return quat_log(quat_multiply(quat_conjugate(q2), q1));
}

}  // namespace ocplab::core
