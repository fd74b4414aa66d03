#include "core/quaternion.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace ocplab::core {
namespace {

Quat<double> random_quat(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
}

Vec3<double> random_vec(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

TEST(Quaternion, ProductMatchesEigenHamiltonProduct) {
  std::mt19937 rng(1);
  for (int k = 0; k < 50; ++k) {
    const Quat<double> a = random_quat(rng), b = random_quat(rng);
    const Quat<double> c = quat_multiply(a, b);
    const Eigen::Quaterniond e = Eigen::Quaterniond(a[0], a[1], a[2], a[3]) * Eigen::Quaterniond(b[0], b[1], b[2], b[3]);
    EXPECT_NEAR(c[0], e.w(), 1e-15);
    EXPECT_NEAR(c[1], e.x(), 1e-15);
    EXPECT_NEAR(c[2], e.y(), 1e-15);
    EXPECT_NEAR(c[3], e.z(), 1e-15);
  }
}

TEST(Quaternion, RotationMatrixIsOrthonormalAndMatchesRotate) {
  std::mt19937 rng(2);
  for (int k = 0; k < 50; ++k) {
    const Quat<double> q = random_quat(rng);
    const Mat3<double> r = rotation_matrix(q);
    Eigen::Matrix3d m;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m(i, j) = r[i][j];
    EXPECT_LT((m.transpose() * m - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    EXPECT_NEAR(m.determinant(), 1.0, 1e-14);
    EXPECT_LT((m - Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix()).norm(), 1e-14);
    const Vec3<double> v = random_vec(rng, 2.0);
    const Vec3<double> rv = rotate(q, v);
    const Vec3<double> back = rotate_inverse(q, rv);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(rv[i], m(i, 0) * v[0] + m(i, 1) * v[1] + m(i, 2) * v[2], 1e-14);
      EXPECT_NEAR(back[i], v[i], 1e-14);
    }
  }
}

TEST(Quaternion, ConjugateIsInverseForUnitQuaternions) {
  std::mt19937 rng(3);
  const Quat<double> q = random_quat(rng);
  const Quat<double> e = quat_multiply(q, quat_conjugate(q));
  EXPECT_NEAR(e[0], 1.0, 1e-15);
  EXPECT_NEAR(std::abs(e[1]) + std::abs(e[2]) + std::abs(e[3]), 0.0, 1e-15);
}

TEST(Quaternion, KinematicsEqualsHalfProductAndThesisQWithScalarLastRows) {
  std::mt19937 rng(4);
  const Quat<double> q = random_quat(rng);
  const Vec3<double> w = random_vec(rng, 3.0);
  const Quat<double> qdot = quat_kinematics(q, w);
  const Quat<double> ref = quat_multiply(q, Quat<double>{0.0, w[0], w[1], w[2]});
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(qdot[i], 0.5 * ref[i], 1e-15);
  // Eq. 4.3's Q(q) lists the derivative rows in the order x, y, z, w.
  const auto qt = Q_matrix_thesis(q);
  const int our_index[4] = {1, 2, 3, 0};
  for (int row = 0; row < 4; ++row) {
    const double v = 0.5 * (qt[row][0] * w[0] + qt[row][1] * w[1] + qt[row][2] * w[2]);
    EXPECT_NEAR(v, qdot[our_index[row]], 1e-15);
  }
  // Taken literally with q = [qw qx qy qz], row 0 would be dqw/dt: it is not.
  const double literal_w = 0.5 * (qt[0][0] * w[0] + qt[0][1] * w[1] + qt[0][2] * w[2]);
  EXPECT_GT(std::abs(literal_w - qdot[0]), 1e-3);
}

TEST(Quaternion, ExpLogRoundTripAndAngles) {
  std::mt19937 rng(5);
  for (int k = 0; k < 100; ++k) {
    const Vec3<double> d = random_vec(rng, 1.7);  // |d| < pi
    const Quat<double> q = quat_exp(d);
    EXPECT_NEAR(quat_norm(q), 1.0, 1e-15);
    const Vec3<double> back = quat_log(q);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(back[i], d[i], 1e-13);
    // log of -q is the same rotation
    const Vec3<double> back2 = quat_log(Quat<double>{-q[0], -q[1], -q[2], -q[3]});
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(back2[i], d[i], 1e-13);
  }
  // Small-angle branch: continuity across the series threshold.
  const Vec3<double> tiny{3e-7, -2e-7, 1e-7};
  const Vec3<double> t = quat_log(quat_exp(tiny));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(t[i], tiny[i], 1e-20);
}

TEST(Quaternion, BoxPlusMinusAreInverse) {
  std::mt19937 rng(6);
  for (int k = 0; k < 50; ++k) {
    const Quat<double> q1 = random_quat(rng), q2 = random_quat(rng);
    const Quat<double> r = quat_plus(q2, quat_minus(q1, q2));
    // Equal up to sign.
    const double s = (r[0] * q1[0] + r[1] * q1[1] + r[2] * q1[2] + r[3] * q1[3]) > 0 ? 1.0 : -1.0;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(s * r[i], q1[i], 1e-12);
  }
}

TEST(Quaternion, ExpDerivativeAtZeroIsHalfIdentity) {
  using D = ad::Dual<double, 3>;
  const Quat<D> q = quat_exp(Vec3<D>{D(0.0, 0), D(0.0, 1), D(0.0, 2)});
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(q[0].d[i], 0.0, 1e-15);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(q[1 + j].d[i], i == j ? 0.5 : 0.0, 1e-15);
  }
}

}  // namespace
}  // namespace ocplab::core
