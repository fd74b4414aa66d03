// Tracking residuals: the hand-written Jacobian equals the AD one for every
// kind of segment (vector, quaternion raw and Delta Theta, wrapped angle, input).
#include <gtest/gtest.h>

#include <random>

#include "core/costs.hpp"
#include "core/ocp.hpp"
#include "core/validation.hpp"
#include "core/derivative_check.hpp"
#include "core/manifold.hpp"
#include "tests/support/test_models.hpp"

namespace ocplab::core {
namespace {

/// A planar rigid body: x = [p (2), theta (angle), v (2)], u (2); only the groups matter.
class PlanarBody : public ModelBase<PlanarBody> {
 public:
  std::string name() const override { return "planar_body"; }
  int nx() const override { return 5; }
  int nu() const override { return 2; }
  int np() const override { return 0; }
  std::vector<StateGroup> state_groups() const override {
    return {{"p", 0, 2, GroupKind::vector}, {"theta", 2, 1, GroupKind::angle}, {"v", 3, 2, GroupKind::vector}};
  }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*p*/, std::span<T> xdot) const {
    xdot[0] = x[3];
    xdot[1] = x[4];
    xdot[2] = u[0] - u[1];
    xdot[3] = u[0];
    xdot[4] = u[1];
  }
};

void expect_jacobians_equal(const Model& model, const std::vector<ResidualSegment>& segments, unsigned seed) {
  const TrackingResidual r(model, segments);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd x(model.nx()), u(model.nu());
    std::vector<double> data(static_cast<std::size_t>(model.nx() + model.nu()));
    for (int i = 0; i < model.nx(); ++i) x[i] = n(rng);
    for (int i = 0; i < model.nu(); ++i) u[i] = n(rng);
    for (double& d : data) d = n(rng);
    for (const int q : model.quaternion_offsets()) {
      x.segment<4>(q).normalize();
      Eigen::Map<Eigen::Vector4d>(data.data() + q).normalize();
    }
    Eigen::VectorXd out_a(r.size()), out_d(r.size());
    Eigen::MatrixXd jx_a(r.size(), model.nx()), ju_a(r.size(), model.nu()), jx_d = jx_a, ju_d = ju_a;
    ASSERT_TRUE(r.analytic_jacobian(x, u, data, out_a, jx_a, ju_a));
    r.ad_jacobian(x, u, data, out_d, jx_d, ju_d);
    EXPECT_LT((out_a - out_d).lpNorm<Eigen::Infinity>(), 1e-15);
    EXPECT_LT((jx_a - jx_d).lpNorm<Eigen::Infinity>(), 1e-14);
    EXPECT_LT((ju_a - ju_d).lpNorm<Eigen::Infinity>(), 1e-14);
  }
}

/// accumulate_gauss_newton against the products of the Jacobian, onto nonzero blocks.
void expect_gauss_newton_equals_products(const Model& model, const std::vector<ResidualSegment>& segments,
                                         unsigned seed) {
  const TrackingResidual r(model, segments);
  std::mt19937 rng(seed);
  std::normal_distribution<double> n;
  const int nx = model.nx(), nu = model.nu();
  for (const bool with_input : {true, false}) {
    Eigen::VectorXd x(nx), u(nu), w(r.size());
    std::vector<double> data(static_cast<std::size_t>(nx + nu));
    for (int i = 0; i < nx; ++i) x[i] = n(rng);
    for (int i = 0; i < nu; ++i) u[i] = n(rng);
    for (double& d : data) d = n(rng);
    for (int i = 0; i < r.size(); ++i) w[i] = std::abs(n(rng)) + 0.1;  // per-row weights (a tuner may set them)
    for (const int q : model.quaternion_offsets()) {
      x.segment<4>(q).normalize();
      Eigen::Map<Eigen::Vector4d>(data.data() + q).normalize();
    }
    Eigen::VectorXd out(r.size()), out_gn(r.size());
    Eigen::MatrixXd jx(r.size(), nx), ju(r.size(), nu);
    r.jacobian(x, u, data, out, jx, ju);
    const Eigen::MatrixXd hxx0 = Eigen::MatrixXd::Random(nx, nx), hux0 = Eigen::MatrixXd::Random(nu, nx),
                          huu0 = Eigen::MatrixXd::Random(nu, nu);
    const Eigen::VectorXd gx0 = Eigen::VectorXd::Random(nx), gu0 = Eigen::VectorXd::Random(nu);
    Eigen::MatrixXd hxx = hxx0, hux = hux0, huu = huu0;
    Eigen::VectorXd gx = gx0, gu = gu0;
    ASSERT_TRUE(r.accumulate_gauss_newton(x, u, data, w, with_input, out_gn, hxx, hux, huu, gx, gu));
    const auto W = w.asDiagonal();
    EXPECT_LT((out_gn - out).lpNorm<Eigen::Infinity>(), 1e-15);
    EXPECT_LT((hxx - hxx0 - 2.0 * jx.transpose() * W * jx).lpNorm<Eigen::Infinity>(), 1e-13);
    EXPECT_LT((gx - gx0 - 2.0 * jx.transpose() * W * out).lpNorm<Eigen::Infinity>(), 1e-13);
    const Eigen::MatrixXd hux_expected = with_input ? Eigen::MatrixXd(hux0 + 2.0 * ju.transpose() * W * jx) : hux0;
    const Eigen::MatrixXd huu_expected = with_input ? Eigen::MatrixXd(huu0 + 2.0 * ju.transpose() * W * ju) : huu0;
    const Eigen::VectorXd gu_expected = with_input ? Eigen::VectorXd(gu0 + 2.0 * ju.transpose() * W * out) : gu0;
    EXPECT_LT((hux - hux_expected).lpNorm<Eigen::Infinity>(), 1e-13) << with_input;
    EXPECT_LT((huu - huu_expected).lpNorm<Eigen::Infinity>(), 1e-13) << with_input;
    EXPECT_LT((gu - gu_expected).lpNorm<Eigen::Infinity>(), 1e-13) << with_input;
  }
}

TEST(TrackingResidual, GaussNewtonBlocksEqualTheProductsOfItsJacobian) {
  const testing::TopModel top;
  expect_gauss_newton_equals_products(top, {{"q", 3.0, AttitudeResidual::dtheta}, {"w", 2.0}, {"s", 1.0}, {"u", 0.5}}, 4);
  expect_gauss_newton_equals_products(top, {{"q", 3.0, AttitudeResidual::raw}, {"u", 0.5}}, 5);
  // Two segments on one group accumulate.
  expect_gauss_newton_equals_products(top, {{"q", 3.0, AttitudeResidual::dtheta}, {"q", 1.0, AttitudeResidual::raw}}, 6);
  // The nonlinear attitude residuals (controller.attitude_error) on the direct path too.
  unsigned seed = 20;
  for (const AttitudeResidual a : {AttitudeResidual::psi, AttitudeResidual::e_R, AttitudeResidual::log}) {
    expect_gauss_newton_equals_products(top, {{"q", 3.0, a}, {"w", 2.0}, {"u", 0.5}}, seed++);
    expect_gauss_newton_equals_products(top, {{"q", 3.0, a}, {"q", 1.0, AttitudeResidual::dtheta}}, seed++);
  }
  const PlanarBody planar;
  expect_gauss_newton_equals_products(planar, {{"p", 1.0}, {"theta", 4.0}, {"v", 2.0}, {"u", 0.1}}, 7);
}

/// A point mass in 3-D: x = [v (3), p (3)] (position second, so its offset is not 0), u (3).
class PointMass3 : public ModelBase<PointMass3> {
 public:
  std::string name() const override { return "point_mass_3"; }
  int nx() const override { return 6; }
  int nu() const override { return 3; }
  int np() const override { return 0; }
  std::vector<StateGroup> state_groups() const override {
    return {{"v", 0, 3, GroupKind::vector}, {"p", 3, 3, GroupKind::vector}};
  }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*p*/, std::span<T> xdot) const {
    for (int i = 0; i < 3; ++i) {
      xdot[i] = u[i];
      xdot[3 + i] = x[i];
    }
  }
};

TEST(SphereObstacleConstraint, AnalyticJacobianEqualsAd) {
  const PlanarBody planar;  // 2-D position: the center's third component is ignored
  const PointMass3 point;   // 3-D position at offset 3
  std::mt19937 rng(8);
  std::normal_distribution<double> n;
  SphereObstacle o;
  o.center = Eigen::Vector3d(0.3, -0.2, 0.7);
  o.radius = 0.5;
  for (const Model* model : {static_cast<const Model*>(&planar), static_cast<const Model*>(&point)}) {
    SCOPED_TRACE(model->name());
    const SphereObstacleConstraint g(*model, "p", o);
    for (int trial = 0; trial < 10; ++trial) {
      Eigen::VectorXd x(model->nx()), u(model->nu());
      for (int i = 0; i < x.size(); ++i) x[i] = n(rng);
      for (int i = 0; i < u.size(); ++i) u[i] = n(rng);
      Eigen::VectorXd out_a(1), out_d(1);
      Eigen::MatrixXd jx_a(1, model->nx()), ju_a(1, model->nu()), jx_d = jx_a, ju_d = ju_a;
      ASSERT_TRUE(g.analytic_jacobian(x, u, {}, out_a, jx_a, ju_a));
      g.ad_jacobian(x, u, {}, out_d, jx_d, ju_d);
      EXPECT_LT(std::abs(out_a[0] - out_d[0]), 1e-14);
      EXPECT_LT((jx_a - jx_d).lpNorm<Eigen::Infinity>(), 1e-14);
      EXPECT_LT((ju_a - ju_d).lpNorm<Eigen::Infinity>(), 1e-14);
    }
  }
}

TEST(SphereObstacleConstraint, AMovingObstacleReadsItsCenterAndExistenceFromTheStageData) {
  const PointMass3 point;  // 3-D position at offset 3
  SphereObstacle o = SphereObstacle::fixed(Eigen::Vector3d(9.0, 9.0, 9.0), 0.5, 0.1, 0.2);  // ignored: the data rule
  const int row = point.nx() + point.nu();
  const SphereObstacleConstraint g(point, "p", o, row);
  std::mt19937 rng(3);
  std::normal_distribution<double> n;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::VectorXd x(point.nx()), u(point.nu()), data = Eigen::VectorXd::Zero(row + 4);
    for (int i = 0; i < x.size(); ++i) x[i] = n(rng);
    for (int i = 0; i < u.size(); ++i) u[i] = n(rng);
    const Eigen::Vector3d c(n(rng), n(rng), n(rng));
    data.segment<3>(row) = c;
    data[row + 3] = 1.0;
    const std::span<const double> d(data.data(), static_cast<std::size_t>(data.size()));
    Eigen::VectorXd out_a(1), out_d(1);
    Eigen::MatrixXd jx_a(1, point.nx()), ju_a(1, point.nu()), jx_d = jx_a, ju_d = ju_a;
    ASSERT_TRUE(g.analytic_jacobian(x, u, d, out_a, jx_a, ju_a));
    g.ad_jacobian(x, u, d, out_d, jx_d, ju_d);
    const double r = o.barrier_radius();
    EXPECT_NEAR(out_a[0], r * r - (x.segment<3>(3) - c).squaredNorm(), 1e-12);
    EXPECT_LT(std::abs(out_a[0] - out_d[0]), 1e-14);
    EXPECT_LT((jx_a - jx_d).lpNorm<Eigen::Infinity>(), 1e-14);
    EXPECT_NEAR(jx_a(0, 3), -2.0 * (x[3] - c[0]), 1e-12);
    // Where the obstacle does not exist: inactive, no gradient.
    data[row + 3] = 0.0;
    ASSERT_TRUE(g.analytic_jacobian(x, u, d, out_a, jx_a, ju_a));
    g.ad_jacobian(x, u, d, out_d, jx_d, ju_d);
    EXPECT_LT(out_a[0], 0.0);
    EXPECT_EQ(out_a[0], out_d[0]);
    EXPECT_EQ(jx_a.lpNorm<Eigen::Infinity>(), 0.0);
    EXPECT_EQ(jx_d.lpNorm<Eigen::Infinity>(), 0.0);
  }
}

TEST(Ocp, AMovingObstacleIsImposedWhereItIsAtEachStagesTime) {
  auto point = std::make_shared<PointMass3>();
  Ocp fixed_only(point, {}, 10, 0.5);
  fixed_only.add_obstacle(SphereObstacle::fixed(Eigen::Vector3d(5.0, 5.0, 5.0), 0.5, 0.0, 0.0), "p");
  EXPECT_EQ(fixed_only.stage_data(3).size(), 9u);  // a static obstacle adds no stage data
  EXPECT_FALSE(fixed_only.has_moving_obstacles());

  Ocp ocp(point, {}, 10, 0.5);
  SphereObstacle o;
  o.center = Eigen::Vector3d(0.0, 1.0, 0.0);
  o.velocity = Eigen::Vector3d(1.0, 0.0, 0.0);
  o.radius = 0.5;
  o.from = 2.0;
  o.until = 4.0;
  ASSERT_TRUE(o.time_varying());
  ocp.add_obstacle(o, "p");
  ASSERT_TRUE(ocp.has_moving_obstacles());
  for (const double t0 : {0.0, 1.5, 3.25}) {
    ocp.set_time_origin(t0);
    for (int k = 0; k <= 10; ++k) {
      const double t = t0 + 0.5 * k;
      const std::span<const double> d = ocp.stage_data(k);
      ASSERT_EQ(d.size(), 13u);
      EXPECT_DOUBLE_EQ(d[9], t);
      EXPECT_DOUBLE_EQ(d[10], 1.0);
      EXPECT_EQ(d[12], (t >= 2.0 && t < 4.0) ? 1.0 : 0.0) << "t0 " << t0 << " k " << k;
    }
  }
  // A trajectory resting at the origin: the sphere passes 1 m away (y) at t = 0 only,
  // but exists from 2 s (x = 2 .. 4): the closest approach in existence is at t = 2.
  ocp.set_time_origin(0.0);
  const Eigen::MatrixXd x = Eigen::MatrixXd::Zero(6, 11);
  EXPECT_NEAR(ocp.min_obstacle_clearance(x), std::sqrt(4.0 + 1.0) - 0.5, 1e-12);
  // The start inside its barrier is an error only while it exists.
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(6);
  x0.segment<3>(3) = o.center_at(2.5);
  ocp.set_initial_state(x0);
  EXPECT_NO_THROW(ocp.validate());  // t0 = 0: not there yet
  ocp.set_time_origin(2.5);
  EXPECT_THROW(ocp.validate(), ValidationError);
  SphereObstacle bad = o;
  bad.until = 1.0;
  try {
    ocp.add_obstacle(bad, "p");
    FAIL() << "until before from accepted";
  } catch (const ValidationError& e) {
    EXPECT_EQ(e.field(), "obstacles[1].until");
  }
}

TEST(TrackingResidual, AnalyticJacobianEqualsAd) {
  const testing::TopModel top;
  expect_jacobians_equal(top, {{"q", 3.0, AttitudeResidual::dtheta}, {"w", 2.0}, {"s", 1.0}, {"u", 0.5}}, 1);
  expect_jacobians_equal(top, {{"q", 3.0, AttitudeResidual::raw}, {"u", 0.5}}, 2);
  expect_jacobians_equal(top, {{"q", 3.0, AttitudeResidual::psi}, {"w", 2.0}, {"u", 0.5}}, 11);
  expect_jacobians_equal(top, {{"q", 3.0, AttitudeResidual::e_R}, {"s", 1.0}}, 12);
  expect_jacobians_equal(top, {{"q", 3.0, AttitudeResidual::log}, {"u", 0.5}}, 13);
  const PlanarBody planar;
  expect_jacobians_equal(planar, {{"p", 1.0}, {"theta", 4.0}, {"v", 2.0}, {"u", 0.1}}, 3);
}

/// Every 3-row attitude residual's Jacobian (in tangent coordinates, J E(x)) against
/// central differences of q (+) h e_k, at random attitudes and at small and large
/// error angles (the log map's series branch near 0, psi's and e_R's kink kept away).
TEST(TrackingResidual, AttitudeResidualJacobiansMatchFiniteDifferencesOnTheManifold) {
  const testing::TopModel top;
  std::mt19937 rng(31);
  std::normal_distribution<double> n;
  const std::vector<int> quats = top.quaternion_offsets();
  for (const AttitudeResidual a :
       {AttitudeResidual::dtheta, AttitudeResidual::psi, AttitudeResidual::e_R, AttitudeResidual::log}) {
    SCOPED_TRACE(static_cast<int>(a));
    const TrackingResidual r(top, {{"q", 2.0, a}, {"w", 1.0}});
    for (int trial = 0; trial < 30; ++trial) {
      Eigen::VectorXd x(top.nx()), u = Eigen::VectorXd::Zero(top.nu());
      for (int i = 0; i < x.size(); ++i) x[i] = n(rng);
      std::vector<double> data(static_cast<std::size_t>(top.nx() + top.nu()), 0.0);
      const Quat<double> qr = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
      for (int i = 0; i < 4; ++i) data[static_cast<std::size_t>(i)] = qr[static_cast<std::size_t>(i)];
      // Error angles: random, then 1e-7 rad (inside the log's series, angle < 2e-6), 3 and 170 degrees.
      const double angles[] = {-1.0, 1e-7, 0.05, 2.967};
      const double angle = angles[trial % 4];
      Quat<double> q = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
      if (angle > 0.0) {
        const Vec3<double> axis{n(rng), n(rng), n(rng)};
        const double s = angle / std::sqrt(dot(axis, axis));
        q = quat_plus(qr, Vec3<double>{s * axis[0], s * axis[1], s * axis[2]});
        if (trial % 3 == 0) q = {-q[0], -q[1], -q[2], -q[3]};
      } else if (std::abs(attitude_error_scalar(q, qr)) < 0.05) {
        continue;  // within 6 degrees of 180: psi and e_R have their kink there
      }
      for (int i = 0; i < 4; ++i) x[i] = q[static_cast<std::size_t>(i)];
      Eigen::VectorXd out(r.size());
      Eigen::MatrixXd jx(r.size(), top.nx()), ju(r.size(), top.nu());
      r.jacobian(x, u, data, out, jx, ju);
      auto f = [&](const Eigen::VectorXd& xx) {
        Eigen::VectorXd o(r.size());
        r.evaluate(xx, u, data, o);
        return o;
      };
      DerivativeCheckOptions o;
      o.step = 1e-6;
      o.tolerance = 1e-7;
      const DerivativeCheckResult c = check_jacobian(f, x, jx * tangent_basis(x, quats), quats, o);
      EXPECT_TRUE(c.ok) << "trial " << trial << ": " << c.report();
    }
  }
}

/// The cost r^T W r of every attitude residual: the same for q and -q; Delta Theta's
/// and e_R's is sin^2(angle/2) <= 1, psi's Psi = 2 - 2 cos(angle/2) <= 2 and the log's
/// the angle squared (the shortest rotation: <= pi^2), at random attitudes.
TEST(TrackingResidual, AttitudeCostsAreSignInvariantAndFollowTheirClosedForms) {
  const testing::TopModel top;
  std::mt19937 rng(32);
  std::normal_distribution<double> n;
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(top.nu());
  for (int trial = 0; trial < 200; ++trial) {
    const Quat<double> qr = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
    const Quat<double> q = quat_normalized(Quat<double>{n(rng), n(rng), n(rng), n(rng)});
    std::vector<double> data(static_cast<std::size_t>(top.nx() + top.nu()), 0.0);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(top.nx()), xm = x;
    for (int i = 0; i < 4; ++i) {
      data[static_cast<std::size_t>(i)] = qr[static_cast<std::size_t>(i)];
      x[i] = q[static_cast<std::size_t>(i)];
      xm[i] = -q[static_cast<std::size_t>(i)];
    }
    const double angle = 2.0 * std::acos(std::min(1.0, std::abs(attitude_error_scalar(q, qr))));  // in [0, pi]
    const std::pair<AttitudeResidual, double> expected[] = {
        {AttitudeResidual::dtheta, std::pow(std::sin(angle / 2.0), 2)},
        {AttitudeResidual::e_R, std::pow(std::sin(angle / 2.0), 2)},
        {AttitudeResidual::psi, 2.0 - 2.0 * std::cos(angle / 2.0)},
        {AttitudeResidual::log, angle * angle}};
    for (const auto& [a, cost] : expected) {
      const TrackingResidual r(top, {{"q", 1.0, a}});
      Eigen::VectorXd rp(3), rm(3);
      r.evaluate(x, u, data, rp);
      r.evaluate(xm, u, data, rm);
      EXPECT_NEAR(rp.squaredNorm(), rm.squaredNorm(), 1e-12) << static_cast<int>(a);
      EXPECT_NEAR(rp.squaredNorm(), cost, 1e-12) << static_cast<int>(a);
      if (a == AttitudeResidual::dtheta) {
        EXPECT_LE(rp.norm(), 1.0 + 1e-15);  // |Delta Theta| <= 1 (App. A)
      }
    }
  }
}

}  // namespace
}  // namespace ocplab::core
