#pragma once
// RotorS-style rotor aerodynamics of the plant (thesis Sec. 5.4, eqs. 5.17-5.20,
// Table 5.3), for rotor speeds in rpm.
//
// For rotor i of a vehicle mounted in a rigid body, with signed speed Omega [rpm]
// (Space CoBot's rotors are reversible), unit thrust axis u_i and hub position r_i
// (body axes, about the body's CoM):
//   F_T = C_T Omega |Omega| u_i                          thrust       (5.17; sgn(n) n^2, eq. 5.22)
//   M_D = -w_i C_M F_T                                   drag moment  (5.20)
//   v_hub = v_body + w x r_i,  v_perp = v_hub - (v_hub . u_i) u_i
//   F_D = -|Omega| C_D v_perp   (applied at the hub)     drag force   (5.18)
//   M_R = +|Omega| C_R v_perp                            rolling moment (5.19)
// The wrench about the body CoM is [F_T + F_D; r_i x (F_T + F_D) + M_D + M_R].
// F_T and M_D are exactly the prediction model's column [u_i; r_i x u_i - w_i (K2/K1) u_i]
// times f_i = C_T Omega |Omega|; F_D and M_R are what the prediction model lacks.
//
// Sign of M_R: the thesis (eq. 5.19) writes +|Omega| C_R v_perp, RotorS's
// gazebo_motor_model.cpp applies rolling_moment = -|omega| C_R v_perp.  We keep
// the thesis's sign (it is the simulator the thesis describes).
#include <Eigen/Core>
#include <array>
#include <span>
#include <string>
#include <vector>

#include "core/dual.hpp"
#include "core/quaternion.hpp"
#include "problems/freeflyer/assembly.hpp"
#include "problems/freeflyer/vehicle.hpp"

namespace ocplab::problems::freeflyer {

struct RotorAero {
  double thrust_constant = 0.0;          // C_T [N / rpm^2]
  double drag_constant = 0.0;            // C_D [N / (rpm m/s)]
  double rolling_moment_constant = 0.0;  // C_R [N m / (rpm m/s)]
  double drag_moment_constant = 0.0;     // C_M [m] (= K2/K1)
  // First-order motor lag dOmega/dt = (cmd - Omega) / tau, tau_up while the speed
  // magnitude rises toward the command, tau_down while it falls.  The defaults are
  // RotorS's (rotors_gazebo_plugins/gazebo_motor_model.h: kDefaultTimeConstantUp =
  // 1/80 s, kDefaultTimeConstantDown = 1/40 s; also the firefly/hummingbird xacros).
  double time_constant_up = 1.0 / 80.0;    // [s]
  double time_constant_down = 1.0 / 40.0;  // [s]
  bool drag = true;       // F_D and M_R on (off: the plant's wrench is the prediction model's)
  bool motor_lag = true;  // rotor speeds are states lagging the command (off: speed = command)

  /// Throws core::ValidationError naming the field ("<prefix>.drag_constant: ...").
  void validate(const std::string& prefix) const;
};

/// The values printed in Table 5.3 (for comparison; the plant derives C_T and C_M
/// from the vehicle design so that plant and prediction model agree by construction).
namespace table_5_3 {
inline constexpr double kThrustConstant = 9.428e-9;
inline constexpr double kDragConstant = 1.344e-6;
inline constexpr double kRollingMomentConstant = 1.667e-8;
inline constexpr double kDragMomentConstant = 6.400e-3;
inline constexpr double kRotorRadius = 5.086e-2;
inline constexpr double kArmLength = 1.600e-1;
}  // namespace table_5_3

/// C_T = design.lambda_rpm, C_M = design.k2_over_k1, C_D and C_R of Table 5.3,
/// RotorS time constants, drag and motor lag on.
RotorAero rotor_aero_for(const VehicleDesign& design);
/// rotor_aero_for(space_cobot()).
RotorAero space_cobot_rotor_aero();

/// One rotor as mounted in a rigid body: hub position about the body's CoM and
/// unit thrust axis, both in body axes.
struct MountedRotor {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
  int spin = 1;
};

/// The rotors of a vehicle mount: position = offset + R r_i, axis = R u_i.
std::vector<MountedRotor> mounted_rotors(const VehicleMount& mount);

/// Adds the rotors' wrenches (body axes, about the body CoM, [F; M]) to `thrust`
/// (F_T, r x F_T, M_D) and, when aero.drag, to `drag` (F_D, r x F_D, M_R).
/// rpm.size() == rotors.size(); v_body is the CoM velocity and w_body the angular
/// velocity, both in body axes.  Written for any scalar (double or ad::Dual).
template <class T>
void accumulate_rotor_wrench(const RotorAero& aero, std::span<const MountedRotor> rotors, std::span<const T> rpm,
                             const core::Vec3<T>& v_body, const core::Vec3<T>& w_body, std::array<T, 6>& thrust,
                             std::array<T, 6>& drag) {
  using ad::abs;
  using std::abs;
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    const MountedRotor& rotor = rotors[i];
    const core::Vec3<T> r{T(rotor.position.x()), T(rotor.position.y()), T(rotor.position.z())};
    const core::Vec3<double> u{rotor.axis.x(), rotor.axis.y(), rotor.axis.z()};
    const T speed = rpm[i];
    const T magnitude = abs(speed);
    const T f = aero.thrust_constant * speed * magnitude;
    const core::Vec3<T> ft{f * u[0], f * u[1], f * u[2]};
    const core::Vec3<T> rxft = core::cross(r, ft);
    const double reaction = -rotor.spin * aero.drag_moment_constant;
    for (int k = 0; k < 3; ++k) {
      thrust[k] += ft[k];
      thrust[3 + k] += rxft[k] + reaction * ft[k];
    }
    if (!aero.drag) continue;
    const core::Vec3<T> wxr = core::cross(w_body, r);
    const core::Vec3<T> hub{v_body[0] + wxr[0], v_body[1] + wxr[1], v_body[2] + wxr[2]};
    const T along = hub[0] * u[0] + hub[1] * u[1] + hub[2] * u[2];
    const core::Vec3<T> perp{hub[0] - along * u[0], hub[1] - along * u[1], hub[2] - along * u[2]};
    const T kd = -aero.drag_constant * magnitude;
    const T kr = aero.rolling_moment_constant * magnitude;
    const core::Vec3<T> fd{kd * perp[0], kd * perp[1], kd * perp[2]};
    const core::Vec3<T> rxfd = core::cross(r, fd);
    for (int k = 0; k < 3; ++k) {
      drag[k] += fd[k];
      drag[3 + k] += rxfd[k] + kr * perp[k];
    }
  }
}

using Wrench = Eigen::Matrix<double, 6, 1>;  // [F; M]

/// A body wrench split into the terms the prediction model has (thrust: F_T, M_D
/// and their moment) and those it lacks (drag: F_D, M_R and the moment of F_D).
struct RotorWrench {
  Wrench thrust = Wrench::Zero();
  Wrench drag = Wrench::Zero();
  [[nodiscard]] Wrench total() const { return thrust + drag; }
};

/// The double-precision convenience form of accumulate_rotor_wrench.
RotorWrench rotor_wrench(const RotorAero& aero, std::span<const MountedRotor> rotors, std::span<const double> rpm,
                         const Eigen::Vector3d& v_body, const Eigen::Vector3d& w_body);

/// Whether the motor lag spins the rotor up (time_constant_up) or down: up while the
/// speed magnitude rises toward the command, i.e. the rotor turns the commanded way
/// (or stands) and is slower than the command; down while it falls, which includes
/// braking toward zero before a reversal (command and speed of opposite signs).
/// The rate (cmd - Omega) / tau is continuous where cmd = Omega and jumps where a
/// reversing rotor passes Omega = 0 (cmd / tau_down to cmd / tau_up): the plant stops
/// its integration there (a CVODE root) instead of stepping across the jump.
inline bool motor_spins_up(double command_rpm, double speed_rpm) {
  if (speed_rpm == 0.0) return command_rpm != 0.0;
  return speed_rpm > 0.0 ? command_rpm > speed_rpm : command_rpm < speed_rpm;
}

/// The rotor-speed derivative of the first-order motor lag [rpm/s], (cmd - Omega) / tau,
/// with tau of the given mode.  Written for any scalar type of the speed (the plant
/// differentiates it).
template <class T>
T motor_lag_rate(const RotorAero& aero, double command_rpm, const T& speed_rpm, bool spin_up) {
  return (command_rpm - speed_rpm) / (spin_up ? aero.time_constant_up : aero.time_constant_down);
}

/// The same with the mode of motor_spins_up at this speed.
template <class T>
T motor_lag_rate(const RotorAero& aero, double command_rpm, const T& speed_rpm) {
  return motor_lag_rate(aero, command_rpm, speed_rpm, motor_spins_up(command_rpm, ad::value_of(speed_rpm)));
}

/// The time after which a rotor at speed_rpm passes zero under the constant command
/// (a reversing rotor brakes with tau_down: tau_down ln(1 - speed / command));
/// +infinity when it does not reverse or has no motor lag.
double motor_lag_zero_time(const RotorAero& aero, double command_rpm, double speed_rpm);

/// The first-order motor lag solved exactly: the speed dt after speed_rpm under the
/// constant command, e^{-t / tau} with tau as motor_spins_up chooses; a reversing rotor
/// brakes with tau_down to zero (motor_lag_zero_time), then spins up from rest with
/// tau_up.  Without motor lag, the command.
double motor_lag_speed(const RotorAero& aero, double command_rpm, double speed_rpm, double dt);

/// The command the motor can follow: clamped to +-max_rpm (max_rpm = 0: unlimited).
double clamp_rotor_command(double command_rpm, double max_rpm);

// --- Shaft power (issue 18, docs/energy.md) ---------------------------------------
// A rotor turning at Omega [rpm] against its drag moment M_D = C_M F_T = C_M C_T Omega^2
// (eq. 5.20; C_M is RotorS's "moment constant", gazebo_motor_model's
// rotor_drag_moment = thrust * moment_constant) takes the shaft power
//   P = M_D |omega| = C_M C_T Omega^2 |Omega| (2 pi / 60)   [W],  omega in rad/s.
// It is the aerodynamic power at the shaft: no motor, ESC or battery losses
// (electrical power = P / efficiency, which the thesis does not give).

/// Shaft power of one rotor at speed_rpm [W].
double rotor_shaft_power(const RotorAero& aero, double speed_rpm);

/// The exact integral [J] of rotor_shaft_power over dt >= 0 for a rotor at speed_rpm
/// under a held command: the motor lag's speed Omega(t) = cmd + (Omega_0 - cmd)
/// e^{-t / tau} (tau chosen as motor_spins_up does; a reversing rotor brakes with
/// tau_down to zero, then spins up with tau_up) makes |Omega|^3 a sum of exponentials
/// on each piece of constant sign, integrated in closed form; without motor lag the
/// speed is the command and the energy P dt.
double rotor_shaft_energy(const RotorAero& aero, double command_rpm, double speed_rpm, double dt);

}  // namespace ocplab::problems::freeflyer
