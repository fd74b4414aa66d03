#include "core/derivative_check.hpp"

#include <gtest/gtest.h>

#include "tests/support/test_models.hpp"

namespace ocplab::core {
namespace {

TEST(DerivativeCheck, AcceptsCorrectAndRejectsWrongJacobian) {
  auto f = [](const Eigen::VectorXd& x) {
    Eigen::VectorXd y(2);
    y << std::sin(x[0]) * x[1], x[0] * x[0] + std::exp(x[1]);
    return y;
  };
  Eigen::VectorXd x(2);
  x << 0.3, -0.8;
  Eigen::MatrixXd j(2, 2);
  j << std::cos(0.3) * -0.8, std::sin(0.3), 0.6, std::exp(-0.8);
  EXPECT_TRUE(check_jacobian(f, x, j, {}).ok);
  Eigen::MatrixXd wrong = j;
  wrong(1, 0) += 1e-4;
  const DerivativeCheckResult r = check_jacobian(f, x, wrong, {});
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.row, 1);
  EXPECT_EQ(r.col, 0);
  EXPECT_NE(r.report().find("MISMATCH"), std::string::npos);
}

TEST(DerivativeCheck, NanInAnalyticJacobianIsAMismatch) {
  auto f = [](const Eigen::VectorXd& x) { return Eigen::VectorXd(x * 2.0); };
  Eigen::VectorXd x = Eigen::VectorXd::Ones(2);
  Eigen::MatrixXd j = 2.0 * Eigen::MatrixXd::Identity(2, 2);
  j(0, 1) = std::nan("");
  EXPECT_FALSE(check_jacobian(f, x, j, {}).ok);
}

TEST(DerivativeCheck, QuaternionSlicesArePerturbedInTheTangentSpace) {
  // f(q) = R(q) e_x: its tangent Jacobian is -R [e_x]x; an ambient (4-column)
  // Jacobian would have the wrong shape, and a wrong tangent one is caught.
  auto f = [](const Eigen::VectorXd& x) {
    const Vec3<double> v = rotate(Quat<double>{x[0], x[1], x[2], x[3]}, Vec3<double>{1.0, 0.0, 0.0});
    return Eigen::VectorXd(Eigen::Vector3d(v[0], v[1], v[2]));
  };
  Eigen::VectorXd q(4);
  q << 0.9, 0.1, -0.3, 0.2;
  q.normalize();
  const Mat3<double> r = rotation_matrix(Quat<double>{q[0], q[1], q[2], q[3]});
  Eigen::Matrix3d rm;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) rm(i, k) = r[i][k];
  Eigen::Matrix3d skew_ex;
  skew_ex << 0, 0, 0, 0, 0, -1, 0, 1, 0;
  const Eigen::MatrixXd j = -rm * skew_ex;
  const std::vector<int> quats{0};
  EXPECT_TRUE(check_jacobian(f, q, j, quats).ok);
  EXPECT_FALSE(check_jacobian(f, q, Eigen::MatrixXd(-j), quats).ok);
}

}  // namespace
}  // namespace ocplab::core
