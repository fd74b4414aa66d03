#pragma once
// Multirotor vehicle design: rotor geometry and the propulsion constants of the
// thesis's Space CoBot (Sec. 4.1.1, Table 5.1, eqs. 5.1-5.9, 5.22-5.25).
//
// Rotor i sits at r_i (vehicle body frame, from the vehicle's CoM) and thrusts
// along the unit axis u_i.  Its scalar force is f_i = K1 n_i^2 (n in rps), i.e.
// f_i = lambda_rpm * sgn(n) n^2 with n in rpm, and its reaction torque is
// -w_i (K2/K1) f_i u_i.  Inside solvers the inputs are the forces f_i in N.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace ocplab::problems::freeflyer {

struct Rotor {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // r_i [m], vehicle body frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();     // u_i, unit thrust direction
  int spin = 1;                                        // w_i in {-1, +1} (eq. 4.7)
};

struct VehicleDesign {
  std::string name = "vehicle";
  double mass = 0.0;                                  // [kg]
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();  // [kg m^2] about its CoM, body axes
  std::vector<Rotor> rotors;
  double k2_over_k1 = 0.0;  // [m] reaction torque per unit thrust
  double lambda_rpm = 0.0;  // [N / rpm^2] thrust per squared rotor speed (eq. 5.8)
  double max_rpm = 0.0;     // rotor speed limit [rpm] (0 = unlimited)

  /// Throws core::ValidationError naming the field (prefix e.g. "vehicles[0]").
  void validate(const std::string& prefix) const;
};

/// Thesis Table 5.1 angles for one rotor: r = d [cos th, sin th, 0],
/// u = [sin th sin phi, -cos th sin phi, cos phi].  (Eq. 4.9 prints the third
/// component of u as cos(theta); Table 5.26 and the geometry use cos(phi): see
/// docs/model-audit.md.)
Rotor rotor_from_angles(double d, double theta_deg, double phi_deg, int spin);

/// K1 from a static thrust measurement (eqs. 5.1-5.3): thrust = K1 (rpm / 60)^2.
double k1_from_thrust(double thrust_newton, double rpm);
/// K2/K1 = (Cp/Ct) D / (2 pi) (eq. 5.4).
double k2_over_k1_from_coefficients(double cp_over_ct, double diameter);

/// The Space CoBot hexarotor of the thesis: d = 0.16 m, Table 5.1 angles, K1 from
/// Table 5.2 (5.32 N at 23754 rpm), K2/K1 from Cp/Ct = 0.397 and D = 0.1016 m,
/// m = 6.047 kg, J of eq. 5.9.  The rotor limit is 10000 rpm (the bound of eq. 5.21).
VehicleDesign space_cobot();

/// The force-input actuation matrix A_N (6 x rotors) of a vehicle mounted with its
/// CoM at `offset` from a reference point and body axes rotated by `rotation`
/// (reference frame <- vehicle frame): column i is
/// [R u_i; (offset + R r_i) x R u_i - w_i (K2/K1) R u_i] (eqs. 5.6, 4.21, 4.32).
Eigen::MatrixXd actuation_matrix(const VehicleDesign& vehicle, const Eigen::Vector3d& offset = Eigen::Vector3d::Zero(),
                                 const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());

/// Rotor force f = lambda sgn(n) n^2 for a rotor speed n in rpm (eq. 5.22).
double rpm_to_force(double rpm, double lambda_rpm);
/// Rotor speed n = sgn(f) sqrt(|f| / lambda) in rpm for a force f in N (eq. 5.25).
double force_to_rpm(double force, double lambda_rpm);

}  // namespace ocplab::problems::freeflyer
