#include "core/model.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <random>

#include "core/derivative_check.hpp"
#include "core/manifold.hpp"
#include "core/validation.hpp"
#include "tests/support/test_models.hpp"

namespace ocplab::core {
namespace {

using testing::TopModel;

Eigen::VectorXd random_top_state(std::mt19937& rng) {
  std::normal_distribution<double> n;
  Eigen::VectorXd x(8);
  for (int i = 0; i < 8; ++i) x[i] = n(rng);
  x.head<4>().normalize();
  return x;
}

TEST(Model, AdJacobianMatchesFiniteDifferencesOnTheManifold) {
  TopModel model;
  const std::vector<double> p{0.2, 0.3, 0.5, 1.7};
  std::mt19937 rng(11);
  std::normal_distribution<double> n;
  for (int k = 0; k < 20; ++k) {
    const Eigen::VectorXd x = random_top_state(rng);
    Eigen::VectorXd u(4);
    for (int i = 0; i < 4; ++i) u[i] = n(rng);
    const DerivativeCheckResult r = check_model_jacobian(model, x, u, p);
    EXPECT_TRUE(r.ok) << r.report();
  }
}

TEST(Model, JacobianValueEqualsEvaluate) {
  TopModel model;
  const std::vector<double> p{0.2, 0.3, 0.5, 1.7};
  std::mt19937 rng(12);
  const Eigen::VectorXd x = random_top_state(rng);
  const Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(4, -1.0, 1.0);
  Eigen::VectorXd f1(8), f2(8);
  Eigen::MatrixXd fx(8, 8), fu(8, 4);
  model.evaluate(x, u, p, f1);
  model.jacobian(x, u, p, f2, fx, fu);
  // Equal to rounding: with FMA (OCPLAB_ARCH) the compiler may fuse a product and a sum in
  // the double evaluation and not in the dual numbers' value parts.
  EXPECT_LE((f1 - f2).cwiseAbs().maxCoeff(), 4 * std::numeric_limits<double>::epsilon() * (1.0 + f1.cwiseAbs().maxCoeff()));
}

// nx + nu = 55 > 40: differentiated in two chunks.
class Wide : public ModelBase<Wide> {
 public:
  std::string name() const override { return "wide"; }
  int nx() const override { return 30; }
  int nu() const override { return 25; }
  int np() const override { return 0; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double>, std::span<T> xdot) const {
    for (int i = 0; i < 30; ++i) xdot[i] = x[i] * x[(i + 7) % 30] + u[i % 25] * u[(i + 3) % 25] * x[i];
  }
};

TEST(Model, ChunkedJacobianEqualsSingleChunk) {
  // Compared with the hand-differentiated Jacobian, entry by entry.
  Wide model;
  Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(30, -1.0, 2.0);
  Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(25, 0.5, -0.5);
  Eigen::VectorXd f(30);
  Eigen::MatrixXd fx(30, 30), fu(30, 25);
  model.jacobian(x, u, {}, f, fx, fu);
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) {
      double expect = 0.0;
      if (j == i) expect += x[(i + 7) % 30] + u[i % 25] * u[(i + 3) % 25];
      if (j == (i + 7) % 30) expect += x[i];
      EXPECT_NEAR(fx(i, j), expect, 1e-14) << i << "," << j;
    }
    for (int j = 0; j < 25; ++j) {
      double expect = 0.0;
      if (j == i % 25) expect += u[(i + 3) % 25] * x[i];
      if (j == (i + 3) % 25) expect += u[i % 25] * x[i];
      EXPECT_NEAR(fu(i, j), expect, 1e-14) << i << "," << j;
    }
  }
}

TEST(Model, DefaultParameterValidationNamesTheEntry) {
  TopModel model;
  const std::vector<double> bad{0.2, std::nan(""), 0.5, 1.0};
  try {
    model.validate_parameters(bad);
    FAIL() << "NaN parameter accepted";
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "parameters[1]");
  }
  EXPECT_THROW(model.validate_parameters(std::vector<double>{1.0}), ValidationError);
}

TEST(Manifold, PlusMinusRoundTripAndTangentBasis) {
  std::mt19937 rng(13);
  const std::vector<int> quats{0};
  const Eigen::VectorXd x = random_top_state(rng);
  Eigen::VectorXd dx(7);
  dx << 0.1, -0.2, 0.05, 0.3, 0.4, -0.5, 0.6;
  const Eigen::VectorXd y = state_plus(x, dx, quats);
  EXPECT_NEAR(y.head<4>().norm(), 1.0, 1e-15);
  EXPECT_LT((state_minus(y, x, quats) - dx).norm(), 1e-13);
  // E(x) is the derivative of x (+) dx at 0.
  const Eigen::MatrixXd e = tangent_basis(x, quats);
  const double h = 1e-6;
  for (int k = 0; k < 7; ++k) {
    Eigen::VectorXd d = Eigen::VectorXd::Zero(7);
    d[k] = h;
    const Eigen::VectorXd col = (state_plus(x, d, quats) - state_plus(x, -d, quats)) / (2 * h);
    EXPECT_LT((col - e.col(k)).norm(), 1e-9);
  }
}

}  // namespace
}  // namespace ocplab::core

namespace ocplab::core {
namespace {

TEST(Model, WeightedHessianMatchesFiniteDifferencesOfTheJacobian) {
  testing::TopModel model;
  const std::vector<double> p{0.2, 0.3, 0.5, 1.7};
  std::mt19937 rng(14);
  const Eigen::VectorXd x = random_top_state(rng);
  Eigen::VectorXd u(4);
  u << 0.3, -0.4, 0.2, 0.6;
  Eigen::VectorXd lambda(8);
  lambda << 0.5, -1.0, 2.0, 0.3, -0.7, 1.1, 0.9, -2.0;
  Eigen::VectorXd f(8);
  Eigen::MatrixXd jx(8, 8), ju(8, 4), h(12, 12);
  model.hessian(x, u, p, lambda, f, jx, ju, h);
  // Values and Jacobian equal the first-order driver's.
  Eigen::VectorXd f1(8);
  Eigen::MatrixXd jx1(8, 8), ju1(8, 4);
  model.jacobian(x, u, p, f1, jx1, ju1);
  EXPECT_LT((f - f1).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((jx - jx1).cwiseAbs().maxCoeff(), 1e-14);
  // Hessian of lambda^T f in ambient coordinates vs central differences of lambda^T J.
  const double step = 1e-6;
  for (int j = 0; j < 12; ++j) {
    Eigen::VectorXd xp = x, xm = x, up = u, um = u;
    if (j < 8) {
      xp[j] += step;
      xm[j] -= step;
    } else {
      up[j - 8] += step;
      um[j - 8] -= step;
    }
    Eigen::VectorXd fp(8), fm(8);
    Eigen::MatrixXd jxp(8, 8), jup(8, 4), jxm(8, 8), jum(8, 4);
    model.jacobian(xp, up, p, fp, jxp, jup);
    model.jacobian(xm, um, p, fm, jxm, jum);
    Eigen::MatrixXd jp(8, 12), jm(8, 12);
    jp << jxp, jup;
    jm << jxm, jum;
    const Eigen::VectorXd col = (jp - jm).transpose() * lambda / (2 * step);
    EXPECT_LT((col - h.col(j)).cwiseAbs().maxCoeff(), 1e-6) << j;
  }
  EXPECT_LT((h - h.transpose()).cwiseAbs().maxCoeff(), 1e-12);
}

}  // namespace
}  // namespace ocplab::core
