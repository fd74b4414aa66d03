#include "core/attitude_error.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

namespace ocplab::core {
namespace {

Quat<double> axis_angle(const Vec3<double>& axis, double angle) {
  const double n = std::sqrt(dot(axis, axis));
  return quat_exp(Vec3<double>{axis[0] / n * angle, axis[1] / n * angle, axis[2] / n * angle});
}

TEST(AttitudeError, DeltaThetaIsVectorPartOfErrorQuaternion) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n;
  for (int k = 0; k < 50; ++k) {
    const Quat<double> q = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
    const Quat<double> r = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
    const Vec3<double> e = attitude_error_dtheta(q, r);
    const Quat<double> qe = quat_multiply(quat_conjugate(r), q);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(e[i], qe[1 + i], 1e-15);
  }
}

TEST(AttitudeError, MagnitudesFollowTheirClosedForms) {
  const Quat<double> ref = axis_angle({0.3, -0.2, 0.9}, 0.7);
  const Vec3<double> axis{1.0, 2.0, -0.5};
  for (double deg = 0; deg <= 360; deg += 15) {
    const double a = deg * std::numbers::pi / 180.0;
    const Quat<double> q = quat_multiply(ref, axis_angle(axis, a));
    const Vec3<double> e = attitude_error_dtheta(q, ref);
    EXPECT_NEAR(std::sqrt(dot(e, e)), std::abs(std::sin(a / 2)), 1e-14) << deg;
    const double psi = attitude_error_psi(rotation_matrix(q), rotation_matrix(ref));
    EXPECT_NEAR(psi, 2.0 - 2.0 * std::abs(std::cos(a / 2)), 1e-7) << deg;
    EXPECT_GE(psi, -1e-12);
    EXPECT_LE(psi, 2.0 + 1e-12);
  }
}

TEST(AttitudeError, ERMatchesDeltaThetaBelow180AndFlipsAbove) {
  const Quat<double> ref = axis_angle({0.0, 0.0, 1.0}, 0.3);
  const Vec3<double> axis{0.2, 0.9, 0.1};
  for (double deg : {10.0, 60.0, 120.0, 170.0, 190.0, 250.0, 350.0}) {
    const double a = deg * std::numbers::pi / 180.0;
    const Quat<double> q = quat_multiply(ref, axis_angle(axis, a));
    const Vec3<double> dt = attitude_error_dtheta(q, ref);
    const Vec3<double> er = attitude_error_eR(rotation_matrix(q), rotation_matrix(ref));
    const double sign = deg < 180.0 ? 1.0 : -1.0;  // e_R jumps at 180 degrees, Delta Theta does not
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(er[i], sign * dt[i], 1e-12) << deg;
  }
}

TEST(AttitudeError, DeltaThetaFlipsSignUnderQuaternionNegationButNormDoesNot) {
  const Quat<double> ref = axis_angle({1.0, 0.0, 0.0}, 0.2);
  const Quat<double> q = axis_angle({0.0, 1.0, 1.0}, 1.1);
  const Vec3<double> a = attitude_error_dtheta(q, ref);
  const Vec3<double> b = attitude_error_dtheta(Quat<double>{-q[0], -q[1], -q[2], -q[3]}, ref);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], -b[i], 1e-15);
  EXPECT_NEAR(dot(a, a), dot(b, b), 1e-15);
}

}  // namespace
}  // namespace ocplab::core
