#include "problems/freeflyer/rotor_aero.hpp"

#include <algorithm>
#include <cmath>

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

double clamp_rotor_command(double command_rpm, double max_rpm) {
  if (max_rpm <= 0.0) return command_rpm;
  return std::clamp(command_rpm, -max_rpm, max_rpm);
}

}  // namespace ocplab::problems::freeflyer
