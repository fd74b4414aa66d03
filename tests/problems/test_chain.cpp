// The "chain" model family (problems/models/chain.cpp): with the end held, the chain keeps
// its energy (kinetic, springs, gravity); its size follows `masses`; AD derivatives
// against finite differences; bad keys named.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/derivative_check.hpp"
#include "integrators/rk4.hpp"
#include "problems/scenario.hpp"
#include "tests/problems/family_test_support.hpp"

namespace ocplab::problems {
namespace {

constexpr double kMass = 0.05, kStiffness = 2.0, kRest = 0.1, kGravity = 9.81;

/// Energy of the chain of `masses` with the parameters above.
double energy(const Eigen::VectorXd& x, int masses) {
  const int n = 3 * masses;
  double e = 0.0;
  Eigen::Vector3d previous = Eigen::Vector3d::Zero();
  for (int j = 1; j <= masses + 1; ++j) {
    const Eigen::Vector3d p = x.segment<3>(3 * (j - 1));  // the end follows the masses
    const double stretch = (p - previous).norm() - kRest;
    e += 0.5 * kStiffness * stretch * stretch;
    if (j <= masses) {
      const Eigen::Vector3d v = x.segment<3>(n + 3 + 3 * (j - 1));
      e += 0.5 * kMass * v.squaredNorm() + kMass * kGravity * p.z();
    }
    previous = p;
  }
  return e;
}

std::string model(int masses) {
  return "model: {family: chain, masses: " + std::to_string(masses) + ", mass: 0.05, stiffness: 2, rest_length: 0.1}\n";
}

TEST(ChainModel, HeldChainKeepsItsEnergy) {
  for (const int masses : {1, 4}) {
    const ModelSetup s = testing::build_family(model(masses));
    ASSERT_EQ(s.model->nx(), 6 * masses + 3);
    integrators::Rk4 rk4(*s.model);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(s.model->nx()), next(s.model->nx());
    for (int j = 1; j <= masses + 1; ++j) x.segment<3>(3 * (j - 1)) << 0.3 * j, 0.05 * j, 0.0;
    const double e0 = energy(x, masses);
    for (int k = 0; k < 1000; ++k) {
      rk4.step(x, Eigen::VectorXd::Zero(3), s.parameters, 1e-3, next);
      x = next;
    }
    EXPECT_NEAR(energy(x, masses), e0, 1e-8 * std::abs(e0)) << masses;
    EXPECT_LT(x[2], -0.05) << masses;  // the first mass fell
  }
}

TEST(ChainModel, AdJacobiansMatchFiniteDifferences) {
  const ModelSetup s = testing::build_family(model(3));
  std::mt19937 rng(83);
  std::normal_distribution<double> n;
  for (int k = 0; k < 10; ++k) {
    Eigen::VectorXd x(21), u(3);
    for (int i = 0; i < 21; ++i) x[i] = n(rng);
    for (int i = 0; i < 3; ++i) u[i] = n(rng);
    const auto r = core::check_model_jacobian(*s.model, x, u, s.parameters);
    EXPECT_TRUE(r.ok) << r.report();
  }
}

TEST(ChainFamily, BadKeysAreNamedAndTheShippedChainLoads) {
  EXPECT_NE(testing::family_error("model: {family: chain, masses: 0}\n").find("model.masses: must be in 1..9"),
            std::string::npos);
  EXPECT_NE(testing::family_error("model: {family: chain, stiffness: -1}\n").find("model.stiffness"), std::string::npos);
  const Scenario s = load_scenario(resolve_scenario("chain_of_masses"));
  EXPECT_EQ(s.model_family, "chain");
  EXPECT_EQ(s.model.model->nx(), 21);
}

}  // namespace
}  // namespace ocplab::problems
