#include "problems/freeflyer/vehicle.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {

namespace {
double deg(double a) { return a * std::numbers::pi / 180.0; }
}  // namespace

void VehicleDesign::validate(const std::string& prefix) const {
  core::require_positive(prefix + ".mass", mass);
  core::require_spd(prefix + ".inertia", inertia);
  if (rotors.empty()) throw core::ValidationError(prefix + ".rotors", "a vehicle needs at least one rotor");
  for (std::size_t i = 0; i < rotors.size(); ++i) {
    const std::string f = prefix + ".rotors[" + std::to_string(i) + "]";
    core::require_finite(f + ".position", rotors[i].position);
    core::require_finite(f + ".axis", rotors[i].axis);
    if (std::abs(rotors[i].axis.norm() - 1.0) > 1e-9) {
      throw core::ValidationError(f + ".axis", "must be a unit vector (norm " + core::format_number(rotors[i].axis.norm()) + ")");
    }
    if (rotors[i].spin != 1 && rotors[i].spin != -1) {
      throw core::ValidationError(f + ".spin", "must be +1 or -1 (got " + std::to_string(rotors[i].spin) + ")");
    }
  }
  core::require_finite(prefix + ".k2_over_k1", k2_over_k1);
  core::require_positive(prefix + ".lambda_rpm", lambda_rpm);
  core::require_nonnegative(prefix + ".max_rpm", max_rpm);
}

Rotor rotor_from_angles(double d, double theta_deg, double phi_deg, int spin) {
  const double th = deg(theta_deg);
  const double ph = deg(phi_deg);
  Rotor r;
  r.position = Eigen::Vector3d(d * std::cos(th), d * std::sin(th), 0.0);
  r.axis = Eigen::Vector3d(std::sin(th) * std::sin(ph), -std::cos(th) * std::sin(ph), std::cos(ph));
  r.spin = spin;
  return r;
}

double k1_from_thrust(double thrust_newton, double rpm) {
  const double rps = rpm / 60.0;
  return thrust_newton / (rps * rps);
}

double k2_over_k1_from_coefficients(double cp_over_ct, double diameter) {
  return cp_over_ct * diameter / (2.0 * std::numbers::pi);
}

VehicleDesign space_cobot() {
  VehicleDesign v;
  v.name = "space_cobot";
  v.mass = 6.047;
  v.inertia = Eigen::Vector3d(0.0376245, 0.0426381, 0.0678863).asDiagonal();
  constexpr double kArm = 0.16;
  constexpr double kTheta[6] = {0, 60, 120, 180, 240, 300};
  constexpr double kPhi[6] = {55, -55, 55, -55, 55, -55};
  constexpr int kSpin[6] = {-1, 1, -1, 1, -1, 1};
  for (int i = 0; i < 6; ++i) v.rotors.push_back(rotor_from_angles(kArm, kTheta[i], kPhi[i], kSpin[i]));
  const double k1 = k1_from_thrust(5.32, 23754.0);
  v.lambda_rpm = k1 / (60.0 * 60.0);
  v.k2_over_k1 = k2_over_k1_from_coefficients(0.397, 0.1016);
  v.max_rpm = 10000.0;
  return v;
}

Eigen::MatrixXd actuation_matrix(const VehicleDesign& vehicle, const Eigen::Vector3d& offset,
                                 const Eigen::Matrix3d& rotation) {
  Eigen::MatrixXd a(6, static_cast<Eigen::Index>(vehicle.rotors.size()));
  for (std::size_t i = 0; i < vehicle.rotors.size(); ++i) {
    const Rotor& r = vehicle.rotors[i];
    const Eigen::Vector3d u = rotation * r.axis;
    const Eigen::Vector3d pos = offset + rotation * r.position;
    const auto col = static_cast<Eigen::Index>(i);
    a.col(col).head<3>() = u;
    a.col(col).tail<3>() = pos.cross(u) - r.spin * vehicle.k2_over_k1 * u;
  }
  return a;
}

double rpm_to_force(double rpm, double lambda_rpm) { return lambda_rpm * rpm * std::abs(rpm); }

double force_to_rpm(double force, double lambda_rpm) {
  const double n = std::sqrt(std::abs(force) / lambda_rpm);
  return force < 0.0 ? -n : n;
}

}  // namespace ocplab::problems::freeflyer
