// The "car" model family (problems/models/car.cpp): a constant speed and steering angle
// drive the circle of radius L / tan(steer); AD derivatives against finite differences;
// bad keys named; the shipped parallel park resolvable by name.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/derivative_check.hpp"
#include "integrators/rk4.hpp"
#include "problems/scenario.hpp"
#include "tests/problems/family_test_support.hpp"

namespace ocplab::problems {
namespace {

TEST(CarModel, ConstantSteeringDrivesTheTurningCircle) {
  const ModelSetup s = testing::build_family("model: {family: car, wheelbase: 1.7}\n");
  integrators::Rk4 rk4(*s.model);
  const double speed = -0.8, steer = 0.35;  // reversing, turning left of the heading
  const double radius = 1.7 / std::tan(steer);
  Eigen::VectorXd x(3), next(3), u(2);
  x << 0.5, -1.0, 0.3;
  u << speed, steer;
  const Eigen::Vector2d center(0.5 - radius * std::sin(0.3), -1.0 + radius * std::cos(0.3));
  for (int k = 0; k < 400; ++k) {
    rk4.step(x, u, s.parameters, 0.01, next);
    x = next;
  }
  const double yaw = 0.3 + speed / radius * 4.0;
  EXPECT_NEAR(x[2], yaw, 1e-12);
  EXPECT_NEAR(x[0], center.x() + radius * std::sin(yaw), 1e-9);
  EXPECT_NEAR(x[1], center.y() - radius * std::cos(yaw), 1e-9);
  EXPECT_GT(std::abs(yaw - 0.3), 0.5);  // a real part of the circle
}

TEST(CarModel, AdJacobiansMatchFiniteDifferences) {
  const ModelSetup s = testing::build_family("model: {family: car}\n");
  std::mt19937 rng(81);
  std::normal_distribution<double> n;
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd x(3), u(2);
    x << n(rng), n(rng), 2.0 * n(rng);
    u << n(rng), 0.5 * std::tanh(n(rng));
    const auto r = core::check_model_jacobian(*s.model, x, u, s.parameters);
    EXPECT_TRUE(r.ok) << r.report();
  }
}

TEST(CarFamily, BadKeysAreNamedAndTheShippedParkLoads) {
  EXPECT_NE(testing::family_error("model: {family: car, wheelbase: 0}\n").find("model.wheelbase: must be positive"),
            std::string::npos);
  EXPECT_NE(testing::family_error("model: {family: car, track: 1}\n").find("model.track"), std::string::npos);
  const Scenario s = load_scenario(resolve_scenario("car_parallel_park"));
  EXPECT_EQ(s.model_family, "car");
  EXPECT_EQ(s.obstacles.size(), 2u);
}

}  // namespace
}  // namespace ocplab::problems
