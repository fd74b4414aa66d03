// Model family "quadrotor": a rigid quadrotor with Euler angles, 12 states, for flights
// through obstacles.  References: D. Mellinger, N. Michael, V. Kumar, "Trajectory
// generation and control for precise aggressive maneuvers with quadrotors", IJRR 31(5),
// 2012, Sec. 2 (the model); T. A. Howell, B. E. Jackson, Z. Manchester, "ALTRO: A Fast
// Solver for Constrained Trajectory Optimization", IROS 2019, Sec. V (a quadrotor
// through obstacles as a benchmark; mass, inertia and arm below are that benchmark's).
//
//   model:
//     family: quadrotor
//     mass: 0.5                      # m [kg], > 0
//     inertia: [0.0023, 0.0023, 0.004]  # Jxx, Jyy, Jzz about the body axes [kg m^2], > 0
//     arm: 0.175                     # rotor distance from the center d [m], > 0
//     torque_coefficient: 0.0245     # yaw torque per newton of thrust c [m], >= 0
//     gravity: 9.81                  # [m/s^2], >= 0
//     clearance_radius: 0.25         # sphere about the center enclosing the rotors [m], >= arm
//
// State x = [p (3), rpy (3), v (3), w (3)]: position [m] and velocity [m/s] in the
// inertial frame (z up), roll, pitch, yaw [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)), body
// rates [rad/s].  Input u = [f1..f4]: rotor thrusts [N] along body z; "+" layout, rotor 1
// on +x, 2 on +y, 3 on -x, 4 on -y, rotors 1 and 3 spinning against 2 and 4.
//
// Dynamics:
//   p' = v,  v' = R [0, 0, f1 + f2 + f3 + f4] / m - [0, 0, g],
//   rpy' = E(roll, pitch)^-1 w  (E^-1 = [[1, sr tp, cr tp], [0, cr, -sr], [0, sr/cp, cr/cp]]),
//   w' = J^-1 (tau - w x J w),  tau = [d (f2 - f4), d (f3 - f1), c (f1 - f2 + f3 - f4)].
// Euler angles are singular at pitch = +-pi/2; bound pitch in the scenario.
// Parameter layout p = [m, Jxx, Jyy, Jzz, d, c, g].
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "core/model.hpp"
#include "core/validation.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace quadrotor {
namespace {

class QuadrotorModel : public core::ModelBase<QuadrotorModel> {
 public:
  [[nodiscard]] std::string name() const override { return "quadrotor"; }
  [[nodiscard]] int nx() const override { return 12; }
  [[nodiscard]] int nu() const override { return 4; }
  [[nodiscard]] int np() const override { return 7; }
  [[nodiscard]] std::vector<core::StateGroup> state_groups() const override {
    using core::GroupKind;
    return {{"p", 0, 3, GroupKind::vector},
            {"rpy", 3, 3, GroupKind::vector},
            {"v", 6, 3, GroupKind::vector},
            {"w", 9, 3, GroupKind::vector}};
  }
  [[nodiscard]] std::vector<std::string> state_names() const override {
    return {"px", "py", "pz", "roll", "pitch", "yaw", "vx", "vy", "vz", "wx", "wy", "wz"};
  }
  [[nodiscard]] std::vector<std::string> input_names() const override { return {"f1", "f2", "f3", "f4"}; }

  void validate_parameters(std::span<const double> p) const override {
    Model::validate_parameters(p);
    core::require_positive("parameters.mass", p[0]);
    for (int i = 1; i <= 3; ++i) core::require_positive("parameters.inertia", p[static_cast<std::size_t>(i)]);
    core::require_positive("parameters.arm", p[4]);
    core::require_nonnegative("parameters.torque_coefficient", p[5]);
    core::require_nonnegative("parameters.gravity", p[6]);
  }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> p, std::span<T> xdot) const {
    using std::cos;
    using std::sin;
    const double m = p[0], jx = p[1], jy = p[2], jz = p[3], d = p[4], c = p[5], g = p[6];
    const T sr = sin(x[3]), cr = cos(x[3]);
    const T sp = sin(x[4]), cp = cos(x[4]);
    const T sy = sin(x[5]), cy = cos(x[5]);
    const T thrust = u[0] + u[1] + u[2] + u[3];
    // Third column of R = Rz Ry Rx: the body z axis in the inertial frame.
    const T zx = cy * sp * cr + sy * sr;
    const T zy = sy * sp * cr - cy * sr;
    const T zz = cp * cr;
    for (int i = 0; i < 3; ++i) xdot[i] = x[6 + i];
    const T wx = x[9], wy = x[10], wz = x[11];
    const T tp = sp / cp;
    xdot[3] = wx + sr * tp * wy + cr * tp * wz;
    xdot[4] = cr * wy - sr * wz;
    xdot[5] = (sr * wy + cr * wz) / cp;
    xdot[6] = zx * thrust * (1.0 / m);
    xdot[7] = zy * thrust * (1.0 / m);
    xdot[8] = zz * thrust * (1.0 / m) - g;
    const T tx = d * (u[1] - u[3]);
    const T ty = d * (u[2] - u[0]);
    const T tz = c * (u[0] - u[1] + u[2] - u[3]);
    xdot[9] = (tx - (jz - jy) * wy * wz) * (1.0 / jx);
    xdot[10] = (ty - (jx - jz) * wz * wx) * (1.0 / jy);
    xdot[11] = (tz - (jy - jx) * wx * wy) * (1.0 / jz);
  }
};

class QuadrotorFamily : public ModelFamily {
 public:
  std::string name() const override { return "quadrotor"; }
  std::string description() const override {
    return "quadrotor with Euler angles (p, rpy, v, w; four rotor thrusts; ALTRO 2019 benchmark)";
  }

  ModelSetup build(const io::YamlReader& section) const override {
    const auto positive = [](double v) { return v > 0.0; };
    const auto nonnegative = [](double v) { return v >= 0.0; };
    const double mass = read_family_scalar(section, "mass", 0.5, positive, "must be positive");
    Eigen::Vector3d inertia(0.0023, 0.0023, 0.004);
    if (const auto node = section.optional("inertia")) {
      inertia = node->as_vector(3);
      if (!inertia.allFinite() || (inertia.array() <= 0.0).any()) node->fail("must be three positive numbers");
    }
    const double arm = read_family_scalar(section, "arm", 0.175, positive, "must be positive");
    const double torque =
        read_family_scalar(section, "torque_coefficient", 0.0245, nonnegative, "must be non-negative");
    const double gravity = read_family_scalar(section, "gravity", 9.81, nonnegative, "must be non-negative");
    const double clearance = read_family_scalar(
        section, "clearance_radius", 0.25, [arm](double v) { return v >= arm; },
        "must enclose the rotors (>= arm " + core::format_number(arm) + ")");
    section.reject_unknown_keys();
    ModelSetup setup;
    setup.model = std::make_shared<QuadrotorModel>();
    setup.parameters = {mass, inertia[0], inertia[1], inertia[2], arm, torque, gravity};
    setup.clearance_radius = clearance;
    setup.properties = {{"mass", mass},
                        {"inertia", {inertia[0], inertia[1], inertia[2]}},
                        {"arm", arm},
                        {"torque_coefficient", torque},
                        {"gravity", gravity},
                        {"hover_thrust_per_rotor", mass * gravity / 4.0}};
    return setup;
  }

  std::string input_unit() const override { return "N"; }
};

}  // namespace
}  // namespace quadrotor

void register_model_family_quadrotor() { register_model_family(std::make_shared<quadrotor::QuadrotorFamily>()); }

}  // namespace ocplab::problems
