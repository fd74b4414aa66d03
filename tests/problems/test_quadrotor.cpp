// The "quadrotor" model family (problems/models/quadrotor.cpp): hover is an equilibrium,
// tilted thrust and differential thrust give the free-body diagram's accelerations,
// torque-free rotation keeps its kinetic energy, AD derivatives against finite differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/derivative_check.hpp"
#include "integrators/rk4.hpp"
#include "problems/scenario.hpp"
#include "tests/problems/family_test_support.hpp"

namespace ocplab::problems {
namespace {

const std::string kModel = "model: {family: quadrotor, mass: 0.8, inertia: [0.004, 0.005, 0.007], arm: 0.2}\n";

TEST(QuadrotorModel, HoverIsAnEquilibriumAndThrustTiltsAsTheFreeBodyDiagramSays) {
  const ModelSetup s = testing::build_family(kModel);
  const double hover = 0.8 * 9.81 / 4.0;
  EXPECT_DOUBLE_EQ(s.model->nx(), 12);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(12), xdot(12);
  x.head<3>() << 1.0, -2.0, 3.0;
  x[5] = 0.7;  // any yaw
  s.model->evaluate(x, Eigen::VectorXd::Constant(4, hover), s.parameters, xdot);
  EXPECT_LT(xdot.cwiseAbs().maxCoeff(), 1e-14);
  // Rolled by phi, zero yaw: the body z axis is (0, -sin phi, cos phi).
  const double phi = 0.3;
  x.setZero();
  x[3] = phi;
  s.model->evaluate(x, Eigen::VectorXd::Constant(4, hover), s.parameters, xdot);
  EXPECT_NEAR(xdot[7], -std::sin(phi) * 4 * hover / 0.8, 1e-13);
  EXPECT_NEAR(xdot[8], std::cos(phi) * 4 * hover / 0.8 - 9.81, 1e-13);
  // Rotor 2 (on +y) above rotor 4: a roll torque 0.2 (f2 - f4) alone.
  x.setZero();
  Eigen::VectorXd u = Eigen::VectorXd::Constant(4, hover);
  u[1] += 0.1;
  u[3] -= 0.1;
  s.model->evaluate(x, u, s.parameters, xdot);
  EXPECT_NEAR(xdot[9], 0.2 * 0.2 / 0.004, 1e-12);
  EXPECT_NEAR(xdot[10], 0.0, 1e-14);
  EXPECT_NEAR(xdot[11], 0.0, 1e-14);
  // Rotors 1 and 3 above 2 and 4 (same total): a yaw torque c (f1 - f2 + f3 - f4) alone.
  u.setConstant(hover);
  u[0] += 0.1;
  u[2] += 0.1;
  u[1] -= 0.1;
  u[3] -= 0.1;
  s.model->evaluate(x, u, s.parameters, xdot);
  EXPECT_NEAR(xdot[9], 0.0, 1e-14);
  EXPECT_NEAR(xdot[10], 0.0, 1e-14);
  EXPECT_NEAR(xdot[11], 0.0245 * 0.4 / 0.007, 1e-12);
  EXPECT_NEAR(xdot[8], 0.0, 1e-13);
}

TEST(QuadrotorModel, TorqueFreeRotationKeepsItsKineticEnergy) {
  const ModelSetup s = testing::build_family("model: {family: quadrotor, mass: 0.8, inertia: [0.004, 0.005, 0.007], "
                                             "arm: 0.2, gravity: 0}\n");
  integrators::Rk4 rk4(*s.model);
  Eigen::VectorXd x = Eigen::VectorXd::Zero(12), next(12);
  x.tail<3>() << 2.0, 0.5, -1.0;  // tumbling; the Euler angles stay away from pitch +-pi/2 in 0.3 s
  const Eigen::Vector3d j(0.004, 0.005, 0.007);
  const auto energy = [&](const Eigen::VectorXd& y) { return 0.5 * (j.array() * y.tail<3>().array().square()).sum(); };
  const double e0 = energy(x);
  for (int k = 0; k < 300; ++k) {
    rk4.step(x, Eigen::VectorXd::Zero(4), s.parameters, 1e-3, next);
    x = next;
  }
  EXPECT_NEAR(energy(x), e0, 1e-10 * e0);
  EXPECT_GT((x.tail<3>() - Eigen::Vector3d(2.0, 0.5, -1.0)).norm(), 1e-3);  // the rates did change
}

TEST(QuadrotorModel, AdJacobiansMatchFiniteDifferences) {
  const ModelSetup s = testing::build_family(kModel);
  std::mt19937 rng(82);
  std::normal_distribution<double> n;
  for (int k = 0; k < 20; ++k) {
    Eigen::VectorXd x(12), u(4);
    for (int i = 0; i < 12; ++i) x[i] = n(rng);
    x[4] = 0.6 * std::tanh(x[4]);  // pitch away from the Euler singularity
    for (int i = 0; i < 4; ++i) u[i] = 2.0 + n(rng);
    const auto r = core::check_model_jacobian(*s.model, x, u, s.parameters);
    EXPECT_TRUE(r.ok) << r.report();
  }
}

TEST(QuadrotorFamily, BadKeysAreNamedAndTheShippedFlightLoads) {
  EXPECT_NE(testing::family_error("model: {family: quadrotor, inertia: [1, 0, 1]}\n").find("model.inertia"),
            std::string::npos);
  EXPECT_NE(testing::family_error("model: {family: quadrotor, arm: 0.3, clearance_radius: 0.2}\n")
                .find("model.clearance_radius: must enclose the rotors"),
            std::string::npos);
  const Scenario s = load_scenario(resolve_scenario("quadrotor_obstacles"));
  EXPECT_EQ(s.model_family, "quadrotor");
  EXPECT_EQ(s.obstacles.size(), 2u);
}

}  // namespace
}  // namespace ocplab::problems
