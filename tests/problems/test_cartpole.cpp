// The "cartpole" model family (problems/models/cartpole.cpp): reachable by name, its
// dynamics keep the Lagrangian's invariants (energy and horizontal momentum without a
// force), instantaneous responses from the free-body diagram, AD derivatives against
// finite differences, and bad `model:` keys named with file:line.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "core/derivative_check.hpp"
#include "core/validation.hpp"
#include "integrators/rk4.hpp"
#include "problems/io/yaml_reader.hpp"
#include "problems/model_family.hpp"
#include "problems/scenario.hpp"
#include "tests/problems/family_test_support.hpp"

namespace ocplab::problems {
namespace {

ModelSetup build(const std::string& yaml) { return testing::build_family(yaml, "cartpole.yaml"); }
std::string error_of(const std::string& yaml) { return testing::family_error(yaml, "cartpole.yaml"); }

constexpr double m1 = 1.3, m2 = 0.4, l = 0.6, g = 9.81;
const std::string kModel = "model: {family: cartpole, cart_mass: 1.3, pole_mass: 0.4, length: 0.6}\n";

/// Energy and horizontal momentum of the cart and the pole's point mass, from their positions
/// (p, 0) and (p + l sin theta, -l cos theta) and velocities.
double energy(const Eigen::VectorXd& x) {
  const double vx = x[2] + l * std::cos(x[1]) * x[3], vy = l * std::sin(x[1]) * x[3];
  return 0.5 * m1 * x[2] * x[2] + 0.5 * m2 * (vx * vx + vy * vy) - m2 * g * l * std::cos(x[1]);
}
double momentum(const Eigen::VectorXd& x) { return m1 * x[2] + m2 * (x[2] + l * std::cos(x[1]) * x[3]); }

TEST(CartPoleFamily, IsFoundThroughTheRegistryWithItsGroups) {
  const ModelSetup s = build(kModel);
  EXPECT_EQ(s.model->name(), "cartpole");
  EXPECT_EQ(s.model->nx(), 4);
  EXPECT_EQ(s.model->nu(), 1);
  EXPECT_EQ(s.parameters, (std::vector<double>{m1, m2, l, g}));
  EXPECT_EQ(s.model->state_names(), (std::vector<std::string>{"p", "theta", "v", "omega"}));
  EXPECT_EQ(s.model->group("theta").kind, core::GroupKind::vector);
  EXPECT_EQ(build("model: {family: cartpole}\n").parameters, (std::vector<double>{1.0, 0.3, 0.5, 9.81}));
}

TEST(CartPoleModel, FreeMotionKeepsEnergyAndHorizontalMomentum) {
  const ModelSetup s = build(kModel);
  integrators::Rk4 rk4(*s.model);
  Eigen::VectorXd x(4), next(4);
  x << 0.2, 2.5, -0.4, 3.0;  // a large swing
  const Eigen::VectorXd u = Eigen::VectorXd::Zero(1);
  const double e0 = energy(x), m0 = momentum(x);
  double travelled = 0.0;
  for (int k = 0; k < 2000; ++k) {
    rk4.step(x, u, s.parameters, 1e-3, next);
    travelled += std::abs(next[1] - x[1]);
    x = next;
  }
  EXPECT_NEAR(energy(x), e0, 1e-9 * std::abs(e0));
  EXPECT_NEAR(momentum(x), m0, 1e-10);
  EXPECT_GT(travelled, 3.0);  // the pole did swing
}

TEST(CartPoleModel, InstantaneousResponsesOfTheFreeBodyDiagram) {
  const ModelSetup s = build(kModel);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(4), xdot(4);
  Eigen::VectorXd u(1);
  u << 2.0;
  // Hanging at rest: the massless rod is vertical, so the force moves the cart alone and
  // the pole's mass keeps still (the pole turns back relative to the cart).
  s.model->evaluate(x, u, s.parameters, xdot);
  EXPECT_NEAR(xdot[2], 2.0 / m1, 1e-14);
  EXPECT_NEAR(xdot[3], -2.0 / (m1 * l), 1e-14);
  // Upright at rest without force: an equilibrium.
  x[1] = std::numbers::pi;
  s.model->evaluate(x, Eigen::VectorXd::Zero(1), s.parameters, xdot);
  EXPECT_LT(xdot.cwiseAbs().maxCoeff(), 1e-14);
  // Horizontal pole at rest without force: the rod carries no load at first, so the
  // pole's mass falls freely (omega' = -g / l) and nothing pushes the cart.
  x << 0.0, std::numbers::pi / 2, 0.0, 0.0;
  s.model->evaluate(x, Eigen::VectorXd::Zero(1), s.parameters, xdot);
  EXPECT_NEAR(xdot[3], -g / l, 1e-12);
  EXPECT_NEAR(xdot[2], 0.0, 1e-14);
}

TEST(CartPoleModel, AdJacobiansMatchFiniteDifferences) {
  const ModelSetup s = build(kModel);
  std::mt19937 rng(71);
  std::normal_distribution<double> n;
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd x(4), u(1);
    x << n(rng), 3.0 * n(rng), n(rng), 2.0 * n(rng);
    u << 5.0 * n(rng);
    const auto r = core::check_model_jacobian(*s.model, x, u, s.parameters);
    EXPECT_TRUE(r.ok) << r.report();
  }
}

TEST(CartPoleFamily, BadKeysAreNamedWithTheirLine) {
  EXPECT_NE(error_of("model:\n  family: cartpole\n  length: 0\n").find("cartpole.yaml:3: model.length: must be positive"),
            std::string::npos)
      << error_of("model:\n  family: cartpole\n  length: 0\n");
  EXPECT_NE(error_of("model: {family: cartpole, gravity: -1}\n").find("model.gravity: must be non-negative"),
            std::string::npos);
  EXPECT_NE(error_of("model: {family: cartpole, pole_mas: 1}\n").find("model.pole_mas"), std::string::npos)
      << error_of("model: {family: cartpole, pole_mas: 1}\n");
}

TEST(CartPoleFamily, ShippedSwingUpIsResolvableByName) {
  const Scenario s = load_scenario(resolve_scenario("cartpole_swingup"));
  EXPECT_EQ(s.model_family, "cartpole");
  EXPECT_EQ(s.knots, 51);
  EXPECT_NEAR(s.goal_state[1], std::numbers::pi, 1e-15);
}

}  // namespace
}  // namespace ocplab::problems
