#include "problems/freeflyer/rotor_aero.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {

void RotorAero::validate(const std::string& prefix) const {
  core::require_positive(prefix + ".thrust_constant", thrust_constant);
  core::require_nonnegative(prefix + ".drag_constant", drag_constant);
  core::require_nonnegative(prefix + ".rolling_moment_constant", rolling_moment_constant);
  core::require_nonnegative(prefix + ".drag_moment_constant", drag_moment_constant);
  core::require_positive(prefix + ".time_constant_up", time_constant_up);
  core::require_positive(prefix + ".time_constant_down", time_constant_down);
}

RotorAero rotor_aero_for(const VehicleDesign& design) {
  RotorAero a;
  a.thrust_constant = design.lambda_rpm;
  a.drag_constant = table_5_3::kDragConstant;
  a.rolling_moment_constant = table_5_3::kRollingMomentConstant;
  a.drag_moment_constant = design.k2_over_k1;
  return a;
}

RotorAero space_cobot_rotor_aero() { return rotor_aero_for(space_cobot()); }

std::vector<MountedRotor> mounted_rotors(const VehicleMount& mount) {
  std::vector<MountedRotor> out;
  out.reserve(mount.design.rotors.size());
  for (const Rotor& r : mount.design.rotors) {
    out.push_back({mount.offset + mount.rotation * r.position, mount.rotation * r.axis, r.spin});
  }
  return out;
}

RotorWrench rotor_wrench(const RotorAero& aero, std::span<const MountedRotor> rotors, std::span<const double> rpm,
                         const Eigen::Vector3d& v_body, const Eigen::Vector3d& w_body) {
  if (rpm.size() != rotors.size()) {
    throw core::ValidationError("rpm", "expected " + std::to_string(rotors.size()) + " rotor speeds (got " +
                                           std::to_string(rpm.size()) + ")");
  }
  std::array<double, 6> thrust{};
  std::array<double, 6> drag{};
  accumulate_rotor_wrench<double>(aero, rotors, rpm, {v_body.x(), v_body.y(), v_body.z()},
                                  {w_body.x(), w_body.y(), w_body.z()}, thrust, drag);
  RotorWrench w;
  for (int k = 0; k < 6; ++k) {
    w.thrust[k] = thrust[k];
    w.drag[k] = drag[k];
  }
  return w;
}

namespace {

constexpr double kRadPerSecPerRpm = 2.0 * 3.14159265358979323846 / 60.0;

/// int_0^T |c + d e^{-t/tau}|^3 dt where c + d e^{-t/tau} keeps one sign on [0, T].
double cube_integral(double c, double d, double tau, double T) {
  if (T <= 0.0) return 0.0;
  const double e1 = -std::expm1(-T / tau), e2 = -std::expm1(-2.0 * T / tau), e3 = -std::expm1(-3.0 * T / tau);
  const double cubed = c * c * c * T + 3.0 * c * c * d * tau * e1 + 1.5 * c * d * d * tau * e2 + d * d * d * tau / 3.0 * e3;
  return std::abs(cubed);
}

}  // namespace

double rotor_shaft_power(const RotorAero& aero, double speed_rpm) {
  return aero.drag_moment_constant * aero.thrust_constant * speed_rpm * speed_rpm * std::abs(speed_rpm) *
         kRadPerSecPerRpm;
}

double rotor_shaft_energy(const RotorAero& aero, double command_rpm, double speed_rpm, double dt) {
  const double k = aero.drag_moment_constant * aero.thrust_constant * kRadPerSecPerRpm;
  if (!aero.motor_lag) return rotor_shaft_power(aero, command_rpm) * dt;
  const double s0 = speed_rpm, cmd = command_rpm;
  if (motor_spins_up(cmd, s0)) return k * cube_integral(cmd, s0 - cmd, aero.time_constant_up, dt);
  const double tau = aero.time_constant_down;
  // Braking (to zero at t0 when reversing, then spinning up from rest toward cmd).
  const double t0 = motor_lag_zero_time(aero, cmd, s0);
  if (t0 >= dt) return k * cube_integral(cmd, s0 - cmd, tau, dt);
  return k * (cube_integral(cmd, s0 - cmd, tau, t0) + cube_integral(cmd, -cmd, aero.time_constant_up, dt - t0));
}

double motor_lag_zero_time(const RotorAero& aero, double command_rpm, double speed_rpm) {
  const double s0 = speed_rpm, cmd = command_rpm;
  const bool reversing = (s0 > 0.0 && cmd < 0.0) || (s0 < 0.0 && cmd > 0.0);
  if (!aero.motor_lag || !reversing) return std::numeric_limits<double>::infinity();
  return aero.time_constant_down * std::log1p(-s0 / cmd);
}

double motor_lag_speed(const RotorAero& aero, double command_rpm, double speed_rpm, double dt) {
  const double s0 = speed_rpm, cmd = command_rpm;
  if (!aero.motor_lag) return cmd;
  // s0 + (cmd - s0)(1 - e^{-dt / tau}): exactly s0 at dt = 0.
  if (motor_spins_up(cmd, s0)) return s0 - (cmd - s0) * std::expm1(-dt / aero.time_constant_up);
  const double t0 = motor_lag_zero_time(aero, cmd, s0);
  if (dt <= t0) return s0 - (cmd - s0) * std::expm1(-dt / aero.time_constant_down);
  return -cmd * std::expm1(-(dt - t0) / aero.time_constant_up);
}

double clamp_rotor_command(double command_rpm, double max_rpm) {
  if (max_rpm <= 0.0) return command_rpm;
  return std::clamp(command_rpm, -max_rpm, max_rpm);
}

}  // namespace ocplab::problems::freeflyer
