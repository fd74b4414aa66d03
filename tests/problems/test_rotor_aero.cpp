#include "problems/freeflyer/rotor_aero.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/model.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"

namespace ocplab::problems::freeflyer {
namespace {

TEST(RotorAero, Table53ThrustAndDragMomentConstantsComeFromTheDesign) {
  const RotorAero a = space_cobot_rotor_aero();
  const VehicleDesign d = space_cobot();
  EXPECT_EQ(a.thrust_constant, d.lambda_rpm);
  EXPECT_EQ(a.drag_moment_constant, d.k2_over_k1);
  // C_T matches Table 5.3 to its printed digits (9.428e-9).
  EXPECT_NEAR(a.thrust_constant, table_5_3::kThrustConstant, 0.5e-12);
  // C_M = K2/K1 = 0.397 * 0.1016 / (2 pi) = 6.41955e-3: Table 5.3 prints 6.400e-3,
  // which matches only to the two digits of eq. 5.4 (6.4e-3); four digits would be 6.420e-3.
  EXPECT_NEAR(a.drag_moment_constant, 6.4e-3, 0.5e-4);
  EXPECT_NEAR(a.drag_moment_constant, 6.420e-3, 0.5e-6);
  EXPECT_GT(std::abs(a.drag_moment_constant - table_5_3::kDragMomentConstant), 1e-5);
  // C_D and C_R are Table 5.3's, which are RotorS's firefly coefficients (8.06428e-5 and
  // 1e-6, per rad/s) divided by 60.
  EXPECT_EQ(a.drag_constant, table_5_3::kDragConstant);
  EXPECT_EQ(a.rolling_moment_constant, table_5_3::kRollingMomentConstant);
  EXPECT_NEAR(table_5_3::kDragConstant, 8.06428e-5 / 60.0, 0.5e-9);
  EXPECT_NEAR(table_5_3::kRollingMomentConstant, 1e-6 / 60.0, 0.5e-11);
  // RotorS's default motor time constants.
  EXPECT_DOUBLE_EQ(a.time_constant_up, 1.0 / 80.0);
  EXPECT_DOUBLE_EQ(a.time_constant_down, 1.0 / 40.0);
  EXPECT_TRUE(a.drag);
  EXPECT_TRUE(a.motor_lag);
}

TEST(RotorAero, ThrustPartIsTheActuationMatrixTimesRotorForces) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> rpm_dist(-9000.0, 9000.0);
  std::normal_distribution<double> n;
  for (const std::string& name : configuration_names()) {
    const RigidAssembly a = configuration_by_name(name);
    for (const VehicleMount& m : a.vehicles) {
      const RotorAero aero = rotor_aero_for(m.design);
      const std::vector<MountedRotor> rotors = mounted_rotors(m);
      std::vector<double> rpm(rotors.size());
      Eigen::VectorXd f(static_cast<Eigen::Index>(rotors.size()));
      for (std::size_t i = 0; i < rpm.size(); ++i) {
        rpm[i] = rpm_dist(rng);
        f[static_cast<Eigen::Index>(i)] = rpm_to_force(rpm[i], m.design.lambda_rpm);
      }
      const Eigen::Vector3d v(n(rng), n(rng), n(rng));
      const Eigen::Vector3d w(n(rng), n(rng), n(rng));
      const RotorWrench wr = rotor_wrench(aero, rotors, rpm, v, w);
      const Wrench expected = m.actuation * f;
      EXPECT_LT((wr.thrust - expected).cwiseAbs().maxCoeff(), 1e-12) << name << " " << m.name;
      EXPECT_GT(wr.drag.norm(), 0.0);  // moving and spinning: drag is present

      RotorAero no_drag = aero;
      no_drag.drag = false;
      const RotorWrench wr0 = rotor_wrench(no_drag, rotors, rpm, v, w);
      EXPECT_EQ(wr0.drag, Wrench::Zero());
      EXPECT_EQ(wr0.thrust, wr.thrust);
    }
  }
}

TEST(RotorAero, DragIsZeroAtRestAndWithoutRotorSpeed) {
  const RigidAssembly a = formation_configuration();
  const RotorAero aero = space_cobot_rotor_aero();
  const std::vector<MountedRotor> rotors = mounted_rotors(a.vehicles[0]);
  const std::vector<double> rpm(rotors.size(), 6000.0);
  EXPECT_EQ(rotor_wrench(aero, rotors, rpm, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()).drag, Wrench::Zero());
  const std::vector<double> zero(rotors.size(), 0.0);
  const RotorWrench w = rotor_wrench(aero, rotors, zero, Eigen::Vector3d(1, 2, 3), Eigen::Vector3d(0.4, 0.5, 0.6));
  EXPECT_EQ(w.total(), Wrench::Zero());
}

TEST(RotorAero, DragForceAndRollingMomentFollowEqs518And519) {
  RotorAero aero = space_cobot_rotor_aero();
  const double c_d = aero.drag_constant;
  const double c_r = aero.rolling_moment_constant;
  const std::vector<MountedRotor> rotor{{Eigen::Vector3d(0.16, 0.0, 0.0), Eigen::Vector3d::UnitZ(), 1}};
  for (const double speed : {5000.0, -5000.0}) {
    const std::vector<double> rpm{speed};
    // Translation along x: v_perp = (1, 0, 0) at the hub.
    RotorWrench w = rotor_wrench(aero, rotor, rpm, Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d::Zero());
    Wrench expected;
    expected << -5000.0 * c_d, 0, 0, 5000.0 * c_r, 0, 0;  // r x F_D = 0 (both along x)
    EXPECT_LT((w.drag - expected).cwiseAbs().maxCoeff(), 1e-18);
    // Translation along the rotor axis: no in-plane velocity, no drag.
    w = rotor_wrench(aero, rotor, rpm, Eigen::Vector3d(0.0, 0.0, 2.0), Eigen::Vector3d::Zero());
    EXPECT_EQ(w.drag, Wrench::Zero());
    // Spin about z: hub velocity w x r = (0, 0.16, 0); F_D = -|Omega| C_D (0, 0.16, 0) at the hub.
    w = rotor_wrench(aero, rotor, rpm, Eigen::Vector3d::Zero(), Eigen::Vector3d(0.0, 0.0, 1.0));
    const double fd = -5000.0 * c_d * 0.16;
    expected << 0, fd, 0, 0, 5000.0 * c_r * 0.16, 0.16 * fd;
    EXPECT_LT((w.drag - expected).cwiseAbs().maxCoeff(), 1e-18);
    // Thrust and drag moment: C_T Omega |Omega| along u, -w C_M F_T.
    const double ft = aero.thrust_constant * speed * std::abs(speed);
    expected << 0, 0, ft, 0, -0.16 * ft, -aero.drag_moment_constant * ft;
    EXPECT_LT((w.thrust - expected).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(RotorAero, TemplatedWrenchDifferentiatesThroughDuals) {
  const RotorAero aero = space_cobot_rotor_aero();
  const std::vector<MountedRotor> rotors = mounted_rotors(single_configuration().vehicles[0]);
  using D = core::Dual20;
  std::vector<D> rpm(rotors.size());
  for (std::size_t i = 0; i < rpm.size(); ++i) {
    rpm[i] = D(3000.0 - 1000.0 * static_cast<double>(i));
    rpm[i].d[i] = 1.0;
  }
  std::array<D, 6> thrust{}, drag{};
  accumulate_rotor_wrench<D>(aero, rotors, rpm, {D(0.3), D(-0.1), D(0.2)}, {D(0.1), D(0.2), D(0.3)}, thrust, drag);
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    // d F_T,z / d Omega_i = 2 C_T |Omega_i| u_i,z.
    const double expected = 2.0 * aero.thrust_constant * std::abs(rpm[i].v) * rotors[i].axis.z();
    EXPECT_NEAR(thrust[2].d[i], expected, 1e-15);
  }
}

TEST(RotorAero, MotorLagUsesUpAndDownTimeConstantsAndClamps) {
  const RotorAero a = space_cobot_rotor_aero();
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, 5000.0, 0.0), 5000.0 / a.time_constant_up);
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, 0.0, 5000.0), -5000.0 / a.time_constant_down);
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, -6000.0, -1000.0), -5000.0 / a.time_constant_up);
  // Against the command: braking toward zero (the magnitude falls) is tau_down ...
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, 2000.0, -1000.0), 3000.0 / a.time_constant_down);
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, -2000.0, 500.0), -2500.0 / a.time_constant_down);
  // ... and from standstill the rotor spins up.
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, -2000.0, 0.0), -2000.0 / a.time_constant_up);
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, 0.0, 0.0), 0.0);
  // Past the command in its own direction it falls back with tau_down.
  EXPECT_DOUBLE_EQ(motor_lag_rate(a, 1000.0, 1500.0), -500.0 / a.time_constant_down);
  EXPECT_DOUBLE_EQ(clamp_rotor_command(12000.0, 10000.0), 10000.0);
  EXPECT_DOUBLE_EQ(clamp_rotor_command(-12000.0, 10000.0), -10000.0);
  EXPECT_DOUBLE_EQ(clamp_rotor_command(12000.0, 0.0), 12000.0);
}

TEST(RotorAero, BadParametersAreRejectedWithTheFieldNamed) {
  const auto message = [](const RotorAero& a) {
    try {
      a.validate("aero");
    } catch (const core::ValidationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  RotorAero a = space_cobot_rotor_aero();
  EXPECT_EQ(message(a), "accepted");
  a.thrust_constant = 0.0;
  EXPECT_EQ(message(a), "aero.thrust_constant: must be positive (got 0)");
  a = space_cobot_rotor_aero();
  a.drag_constant = std::nan("");
  EXPECT_EQ(message(a), "aero.drag_constant: must be finite (got nan)");
  a = space_cobot_rotor_aero();
  a.rolling_moment_constant = -1.0;
  EXPECT_EQ(message(a), "aero.rolling_moment_constant: must be non-negative (got -1)");
  a = space_cobot_rotor_aero();
  a.time_constant_down = 0.0;
  EXPECT_EQ(message(a), "aero.time_constant_down: must be positive (got 0)");
  const std::vector<MountedRotor> one(1);
  EXPECT_THROW(rotor_wrench(space_cobot_rotor_aero(), one, std::vector<double>{1.0, 2.0}, Eigen::Vector3d::Zero(),
                            Eigen::Vector3d::Zero()),
               core::ValidationError);
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
