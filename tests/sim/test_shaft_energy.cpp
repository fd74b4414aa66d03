// The rotors' shaft power (P = C_M C_T Omega^2 |Omega| 2 pi / 60) and its exact
// integration by the plant (issue 18, docs/energy.md).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/rotor_aero.hpp"
#include "sim/plant.hpp"

namespace ocplab::sim {
namespace {

namespace fr = problems::freeflyer;
constexpr double kPi = 3.14159265358979323846;

fr::RotorAero hand_rotor(bool lag) {
  fr::RotorAero a;
  a.thrust_constant = 1e-8;       // [N/rpm^2]
  a.drag_moment_constant = 0.01;  // [m]
  a.motor_lag = lag;
  return a;
}

/// int_0^T P(Omega(t)) dt by integrating dOmega/dt (motor_lag_rate, the plant's own
/// law, modes re-evaluated every step) and the power with a fine midpoint rule.
double quadrature(const fr::RotorAero& a, double cmd, double s0, double T, int steps) {
  const double h = T / steps;
  double s = s0, e = 0.0;
  for (int i = 0; i < steps; ++i) {
    // RK2 midpoint on the speed; midpoint rule on the power.
    const double mid = s + 0.5 * h * fr::motor_lag_rate(a, cmd, s);
    e += h * fr::rotor_shaft_power(a, mid);
    s += h * fr::motor_lag_rate(a, cmd, mid);
  }
  return e;
}

TEST(ShaftEnergy, PowerOfAHandComputedRotor) {
  // 6000 rpm: thrust 1e-8 * 6000^2 = 0.36 N, drag moment 0.01 * 0.36 = 3.6e-3 N m,
  // omega = 6000 * 2 pi / 60 = 628.3185307 rad/s, P = 3.6e-3 * 628.3185307 = 2.261946711 W.
  const fr::RotorAero a = hand_rotor(false);
  EXPECT_NEAR(fr::rotor_shaft_power(a, 6000.0), 2.261946711, 1e-9);
  EXPECT_NEAR(fr::rotor_shaft_power(a, -6000.0), 2.261946711, 1e-9);  // reversed: the same power
  EXPECT_DOUBLE_EQ(fr::rotor_shaft_power(a, 0.0), 0.0);
  // Space CoBot's rotor (C_T = lambda_rpm, C_M = K2/K1 of the design) at 5000 rpm against the same formula by hand.
  const fr::RotorAero s = fr::space_cobot_rotor_aero();
  const double thrust = s.thrust_constant * 5000.0 * 5000.0;
  EXPECT_NEAR(fr::rotor_shaft_power(s, 5000.0), s.drag_moment_constant * thrust * 5000.0 * 2.0 * kPi / 60.0, 1e-12);
}

TEST(ShaftEnergy, ClosedFormMatchesQuadratureOfTheLag) {
  const fr::RotorAero a = hand_rotor(true);
  struct Case {
    double cmd, s0, T;
  };
  // Spin-up from rest, spin-down, a reversal that crosses zero inside the interval, and one that does not.
  for (const Case& c : {Case{6000, 0, 0.1}, Case{2000, 6000, 0.1}, Case{-5000, 5000, 0.1}, Case{-5000, 5000, 0.005},
                        Case{3000, 3000, 0.2}}) {
    SCOPED_TRACE(std::to_string(c.cmd) + " from " + std::to_string(c.s0));
    const double exact = fr::rotor_shaft_energy(a, c.cmd, c.s0, c.T);
    const double coarse = quadrature(a, c.cmd, c.s0, c.T, 2000);
    const double fine = quadrature(a, c.cmd, c.s0, c.T, 20000);
    // The quadrature converges (second order) to the closed form.
    EXPECT_LT(std::abs(fine - exact), std::abs(coarse - exact) + 1e-12);
    EXPECT_NEAR(fine, exact, 1e-6 * std::max(1.0, exact));
  }
  // Splitting an interval changes nothing (the closed form composes exactly).
  const double whole = fr::rotor_shaft_energy(a, 6000, 0, 0.1);
  const double s_half = 6000.0 * -std::expm1(-0.05 / a.time_constant_up);
  EXPECT_NEAR(fr::rotor_shaft_energy(a, 6000, 0, 0.05) + fr::rotor_shaft_energy(a, 6000, s_half, 0.05), whole, 1e-12);
}

TEST(ShaftEnergy, ConstantCommandHoverIsPowerTimesDuration) {
  const fr::RigidAssembly assembly = fr::single_configuration();
  State13 x = State13::Zero();
  x[6] = 1.0;
  Plant plant = Plant::from_assembly(assembly, x);
  const std::string vehicle = plant.vehicle_names().front();
  const std::vector<double> rpm = {3000, -3000, 3000, -3000, 3000, -3000};
  plant.set_rotor_speeds_rpm(vehicle, rpm);  // at speed from the start: the speed stays the command
  const fr::RotorAero aero = fr::space_cobot_rotor_aero();
  double power = 0.0;
  for (double r : rpm) power += fr::rotor_shaft_power(aero, r);
  EXPECT_NEAR(plant.shaft_power_W(), power, 1e-12 * power);
  const double T = 10.0;
  for (int k = 0; k < 100; ++k) ASSERT_TRUE(plant.advance(T / 100).ok());
  EXPECT_NEAR(plant.shaft_energy_J(), power * T, 1e-6 * power * T);
  EXPECT_NEAR(plant.shaft_energy_J(vehicle), power * T, 1e-6 * power * T);
}

TEST(ShaftEnergy, PlantIntegralDoesNotDependOnTheTick) {
  // A command step from rest (motor lag on): one advance of 1 s, or 1000 of 1 ms.
  const fr::RigidAssembly assembly = fr::single_configuration();
  State13 x = State13::Zero();
  x[6] = 1.0;
  const std::vector<double> rpm = {4000, -2000, 1000, -4000, 2500, -500};
  double energy[2];
  for (int n : {1, 1000}) {
    Plant plant = Plant::from_assembly(assembly, x);
    plant.set_commands(plant.vehicle_names().front(), rpm);
    for (int k = 0; k < n; ++k) ASSERT_TRUE(plant.advance(1.0 / n).ok());
    energy[n == 1 ? 0 : 1] = plant.shaft_energy_J();
  }
  EXPECT_GT(energy[0], 0.0);
  EXPECT_NEAR(energy[0], energy[1], 1e-7 * energy[0]);
  // Against the quadrature of each rotor's lag from rest.
  const fr::RotorAero aero = fr::space_cobot_rotor_aero();
  double expected = 0.0;
  for (double r : rpm) expected += quadrature(aero, r, 0.0, 1.0, 200000);
  EXPECT_NEAR(energy[0], expected, 1e-6 * expected);
}

}  // namespace
}  // namespace ocplab::sim
