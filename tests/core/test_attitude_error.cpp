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

TEST(AttitudeError, ResidualFormsEqualTheMatrixForms) {
  std::mt19937 rng(9);
  std::normal_distribution<double> n;
  for (int k = 0; k < 100; ++k) {
    const Quat<double> q = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
    const Quat<double> ref = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
    const Mat3<double> r = rotation_matrix(q), rr = rotation_matrix(ref);
    // Psi's residual has squared norm Psi (eq. A.13).
    const Vec3<double> p = attitude_error_psi_residual(q, ref);
    EXPECT_NEAR(dot(p, p), attitude_error_psi(r, rr), 1e-12);
    // e_R's quaternion form is eq. A.14 (corrected) away from 180 degrees.
    if (std::abs(attitude_error_scalar(q, ref)) > 1e-3) {
      const Vec3<double> a = attitude_error_eR_quaternion(q, ref), b = attitude_error_eR(r, rr);
      for (int i = 0; i < 3; ++i) EXPECT_NEAR(a[i], b[i], 1e-10);
    }
    // The log's norm is the shortest rotation angle between q and ref, and exp brings it back.
    const Vec3<double> l = attitude_error_log(q, ref);
    const double angle = 2.0 * std::acos(std::min(1.0, std::abs(attitude_error_scalar(q, ref))));
    EXPECT_NEAR(std::sqrt(dot(l, l)), angle, 1e-12);
    const Quat<double> back = quat_plus(ref, l);
    EXPECT_NEAR(std::abs(back[0] * q[0] + back[1] * q[1] + back[2] * q[2] + back[3] * q[3]), 1.0, 1e-12);
  }
}

TEST(AttitudeError, LogMapGrowsWithTheAngleAndFlipsAt180) {
  const Quat<double> ref = axis_angle({0.3, -0.2, 0.9}, 0.7);
  const Vec3<double> axis{0.0, 0.0, 1.0};
  for (const double deg : {10.0, 90.0, 170.0, 179.0, 181.0, 190.0, 350.0}) {
    const double a = deg * std::numbers::pi / 180.0;
    const Vec3<double> l = attitude_error_log(quat_multiply(ref, axis_angle(axis, a)), ref);
    // Below 180 degrees: +a about the axis; above: the shorter way, -(360 - a).
    const double expected = deg < 180.0 ? a : a - 2.0 * std::numbers::pi;
    EXPECT_NEAR(l[0], 0.0, 1e-12) << deg;
    EXPECT_NEAR(l[1], 0.0, 1e-12) << deg;
    EXPECT_NEAR(l[2], expected, 1e-12) << deg;
  }
}

}  // namespace
}  // namespace ocplab::core
