#pragma once
// Model verification (thesis Sec. 6.1): for a set of rotor inputs, the plant's
// linear and angular accelerations against the prediction model's.
//
// The plant side is Plant::acceleration() (RotorS-style rotor aerodynamics, rotor
// speeds = the inputs, motor lag irrelevant); the model side is FreeFlyerModel with
// rotor forces f = lambda_rpm rpm |rpm| (eq. 5.22).  With drag off the two agree to
// rounding; with drag on they differ by exactly the rotor drag force and rolling
// moment (eqs. 5.18-5.19).  Inputs beyond a vehicle's max_rpm are clamped by the
// plant only, so they show up as differences.
#include <Eigen/Core>
#include <iosfwd>
#include <string>
#include <vector>

#include "problems/freeflyer/assembly.hpp"

namespace ocplab::sim {

struct AccelerationCheck {
  std::vector<double> rpm;  // rotor speeds, assembly input order [rpm]
  Eigen::Vector3d linear_plant = Eigen::Vector3d::Zero();   // CoM acceleration, inertial axes [m/s^2]
  Eigen::Vector3d linear_model = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_plant = Eigen::Vector3d::Zero();  // dw/dt, body axes [rad/s^2]
  Eigen::Vector3d angular_model = Eigen::Vector3d::Zero();

  [[nodiscard]] Eigen::Vector3d linear_difference() const { return linear_plant - linear_model; }
  [[nodiscard]] Eigen::Vector3d angular_difference() const { return angular_plant - angular_model; }
};

struct VerifyOptions {
  bool drag = false;  // rotor drag force and rolling moment in the plant
  // The state the accelerations are evaluated at (CoM of the assembly).  Drag needs
  // motion, so the default is moving; the gyroscopic term w x J w is in both sides.
  Eigen::Vector3d velocity = Eigen::Vector3d(0.3, -0.2, 0.1);          // inertial [m/s]
  Eigen::Vector3d angular_velocity = Eigen::Vector3d(0.1, -0.2, 0.3);  // body axes [rad/s]
  Eigen::Vector4d attitude = Eigen::Vector4d(1.0, 0.0, 0.0, 0.0);      // [w x y z], unit
  // One entry per case, num_inputs() rotor speeds each [rpm]; empty = default_verification_inputs().
  std::vector<std::vector<double>> inputs;
};

/// The deterministic default set for num_inputs rotors: each rotor alone at +5000
/// and at -5000 rpm, all at +5000, all at -5000, then four mixed patterns
/// (alternating +-5000; a ramp 1000..6000; a signed ramp; first half +8000 and
/// second half -4000).  2 num_inputs + 6 cases.
std::vector<std::vector<double>> default_verification_inputs(int num_inputs);

/// Plant vs model accelerations for every input.  Throws core::ValidationError
/// ("inputs[i]...", "attitude", "velocity", ...) on bad options.
std::vector<AccelerationCheck> verify_plant(const problems::freeflyer::RigidAssembly& assembly,
                                            const VerifyOptions& options = {});

/// Largest |component| of the linear / angular differences over all checks.
double max_linear_difference(const std::vector<AccelerationCheck>& checks);
double max_angular_difference(const std::vector<AccelerationCheck>& checks);

/// CSV with a header: case, rpm_1..rpm_n, then for linear and angular each of
/// plant, model, difference (x, y, z), full precision.
void write_csv(std::ostream& out, const std::vector<AccelerationCheck>& checks);
/// The same to a file, written whole or not at all (via a temporary and rename);
/// throws std::runtime_error naming the path on failure.
void write_csv(const std::string& path, const std::vector<AccelerationCheck>& checks);

}  // namespace ocplab::sim
