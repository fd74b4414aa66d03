#include "integrators/rk4.hpp"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <random>

#include "core/derivative_check.hpp"
#include "core/manifold.hpp"
#include "core/validation.hpp"
#include "integrators/cvode.hpp"
#include "integrators/model_ode.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/test_models.hpp"

namespace ocplab::integrators {
namespace {

using testing::LinearModel;
using testing::TopModel;

const std::vector<double> kTopParams{0.2, 0.3, 0.5, 1.7};

Eigen::VectorXd top_state() {
  Eigen::VectorXd x(8);
  x << 0.8, 0.1, -0.4, 0.3, 1.5, -0.7, 2.1, 0.4;
  x.head<4>().normalize();
  return x;
}

TEST(Rk4, SensitivitiesMatchFiniteDifferencesOfTheDiscreteMap) {
  TopModel model;
  for (int substeps : {1, 3}) {
    Rk4 rk4(model, {.substeps = substeps});
    const Eigen::VectorXd x = top_state();
    Eigen::VectorXd u(4);
    u << 0.3, -0.2, 0.5, 0.1;
    const double h = 0.1;
    Eigen::VectorXd xn(8);
    Eigen::MatrixXd a(8, 8), b(8, 4);
    rk4.step_with_sensitivities(x, u, kTopParams, h, xn, a, b);
    Eigen::VectorXd xn2(8);
    rk4.step(x, u, kTopParams, h, xn2);
    EXPECT_LT((xn - xn2).cwiseAbs().maxCoeff(), 1e-15);

    Eigen::VectorXd z(12);
    z << x, u;
    Eigen::MatrixXd jz(8, 11);
    jz << a * core::tangent_basis(x, model.quaternion_offsets()), b;
    auto f = [&](const Eigen::VectorXd& zz) {
      Eigen::VectorXd out(8);
      rk4.step(zz.head(8), zz.tail(4), kTopParams, h, out);
      return out;
    };
    const auto r = core::check_jacobian(f, z, jz, model.quaternion_offsets());
    EXPECT_TRUE(r.ok) << "substeps " << substeps << ": " << r.report();
  }
}

TEST(Rk4, ExactForLinearSystemsUpToFourthOrderTaylor) {
  // For xdot = A x + B u, one RK4 step equals the degree-4 Taylor polynomial of e^{Ah}.
  LinearModel model;
  const std::vector<double> p{0.0, 1.0, -4.0, -0.4, 0.0, 1.0};
  Eigen::Matrix2d a;
  a << 0.0, 1.0, -4.0, -0.4;
  Eigen::Vector2d bvec(0.0, 1.0);
  Rk4 rk4(model);
  const double h = 0.05;
  Eigen::VectorXd x(2), u(1), xn(2);
  x << 1.0, -0.5;
  u << 0.7;
  rk4.step(x, u, p, h, xn);
  Eigen::Matrix2d ah = a * h, term = Eigen::Matrix2d::Identity(), phi = Eigen::Matrix2d::Identity();
  Eigen::Matrix2d gamma = Eigen::Matrix2d::Identity() * h, gterm = Eigen::Matrix2d::Identity() * h;
  for (int k = 1; k <= 4; ++k) {
    term = term * ah / k;
    phi += term;
  }
  for (int k = 1; k <= 3; ++k) {  // the input enters with h (I + Ah/2 + (Ah)^2/6 + (Ah)^3/24)
    gterm = gterm * ah / (k + 1);
    gamma += gterm;
  }
  const Eigen::Vector2d expect = phi * x + gamma * bvec * u[0];
  EXPECT_LT((xn - expect).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Rk4, ConvergesWithOrderFourAgainstTightCvode) {
  // Forced asymmetric top over 1 s: the RK4 error against a CVODE solution at
  // rtol 1e-13 falls by 2^4 per halving of the step.
  TopModel model;
  const Eigen::VectorXd x0 = top_state();
  Eigen::VectorXd u(4);
  u << 0.05, -0.03, 0.02, 0.1;
  ModelOdeSystem ode(model, std::span<const double>(u.data(), 4), kTopParams);
  Cvode cvode(ode, {.rtol = 1e-13, .atol = 1e-15, .max_steps = 1000000});
  cvode.reset(0.0, std::span<const double>(x0.data(), 8));
  Eigen::VectorXd ref(8);
  ASSERT_TRUE(cvode.advance(1.0, std::span<double>(ref.data(), 8)).status.ok());
  auto integrate = [&](int steps) {
    Rk4 rk4(model, {.substeps = steps, .normalize_quaternions = false});
    Eigen::VectorXd x(8);
    rk4.step(x0, u, kTopParams, 1.0, x);
    return x;
  };
  double prev = 0.0;
  for (int steps : {8, 16, 32, 64}) {
    const double err = (integrate(steps) - ref).norm();
    if (prev > 0.0) {
      const double order = std::log2(prev / err);
      EXPECT_GT(order, 3.7) << steps;
      EXPECT_LT(order, 4.3) << steps;
    }
    prev = err;
  }
  EXPECT_LT(prev, 1e-7);
}

TEST(Rk4, QuaternionNormStaysUnitOverManySteps) {
  TopModel model;
  Rk4 rk4(model);
  Eigen::VectorXd x = top_state();
  Eigen::VectorXd u(4);
  u << 0.01, -0.02, 0.015, 0.0;
  Eigen::VectorXd xn(8);
  double worst = 0.0;
  for (int k = 0; k < 100000; ++k) {
    rk4.step(x, u, kTopParams, 0.01, xn);
    x = xn;
    x[7] = 0.0;  // keep the scalar state bounded
    worst = std::max(worst, std::abs(x.head<4>().norm() - 1.0));
  }
  EXPECT_LT(worst, 1e-12);
}

TEST(Rk4, StepsDoNotAllocate) {
  OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING();
  TopModel model;
  Rk4 rk4(model, {.substeps = 2});
  const Eigen::VectorXd x = top_state();
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(4, 0.1);
  Eigen::VectorXd xn(8);
  Eigen::MatrixXd a(8, 8), b(8, 4);
  const ocplab::testing::AllocationScope scope;
  rk4.step(x, u, kTopParams, 0.1, xn);
  rk4.step_with_sensitivities(x, u, kTopParams, 0.1, xn, a, b);
  EXPECT_EQ(scope.count(), 0);
}

TEST(Rk4, RejectsBadOptions) {
  TopModel model;
  try {
    Rk4 rk4(model, {.substeps = 0});
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "rk4.substeps");
  }
}

}  // namespace
}  // namespace ocplab::integrators

namespace ocplab::integrators {
namespace {

TEST(Rk4, SecondOrderSensitivitiesMatchFiniteDifferences) {
  testing::TopModel model;
  Rk4 rk4(model, {.substeps = 2});
  const Eigen::VectorXd x = top_state();
  Eigen::VectorXd u(4);
  u << 0.3, -0.2, 0.5, 0.1;
  Eigen::VectorXd lambda = Eigen::VectorXd::LinSpaced(8, -1.0, 1.5);
  Eigen::VectorXd xn(8);
  Eigen::MatrixXd a(8, 8), b(8, 4), h(12, 12);
  rk4.step_second_order(x, u, kTopParams, 0.1, lambda, xn, a, b, h);
  Eigen::VectorXd xn1(8);
  Eigen::MatrixXd a1(8, 8), b1(8, 4);
  rk4.step_with_sensitivities(x, u, kTopParams, 0.1, xn1, a1, b1);
  EXPECT_LT((a - a1).cwiseAbs().maxCoeff(), 1e-14);
  const double step = 1e-6;
  for (int j = 0; j < 12; ++j) {
    Eigen::VectorXd xp = x, xm = x, up = u, um = u;
    (j < 8 ? xp[j] : up[j - 8]) += step;
    (j < 8 ? xm[j] : um[j - 8]) -= step;
    Eigen::VectorXd o(8);
    Eigen::MatrixXd ap(8, 8), bp(8, 4), am(8, 8), bm(8, 4);
    rk4.step_with_sensitivities(xp, up, kTopParams, 0.1, o, ap, bp);
    rk4.step_with_sensitivities(xm, um, kTopParams, 0.1, o, am, bm);
    Eigen::MatrixXd jp(8, 12), jm(8, 12);
    jp << ap, bp;
    jm << am, bm;
    const Eigen::VectorXd col = (jp - jm).transpose() * lambda / (2 * step);
    EXPECT_LT((col - h.col(j)).cwiseAbs().maxCoeff(), 1e-6) << j;
  }
}

}  // namespace
}  // namespace ocplab::integrators

namespace ocplab::integrators {
namespace {

TEST(Rk4, VariationalSensitivitiesNeedAnAnalyticJacobian) {
  testing::TopModel model;
  try {
    Rk4 rk4(model, {.sensitivities = Sensitivities::variational});
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "rk4.sensitivities");
  }
  Rk4 automatic(model);  // falls back to AD through RK4
  Eigen::VectorXd xn(8);
  Eigen::MatrixXd a(8, 8), b(8, 4);
  automatic.step_with_sensitivities(top_state(), Eigen::VectorXd::Zero(4), kTopParams, 0.1, xn, a, b);
  EXPECT_TRUE(a.allFinite());
}

}  // namespace
}  // namespace ocplab::integrators
