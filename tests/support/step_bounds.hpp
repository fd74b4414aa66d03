#pragma once
// The thesis's step bounds for small free-flyer OCPs in the backend tests: every
// rotor within 4000 rpm (eq. 6.2) and |v| <= 0.4 m/s per axis.
#include <Eigen/Core>
#include <limits>

#include "core/ocp.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/vehicle.hpp"

namespace ocplab::testing {

inline void set_step_bounds(core::Ocp& ocp, const problems::freeflyer::RigidAssembly& assembly) {
  const double f_max = problems::freeflyer::rpm_to_force(4000.0, assembly.vehicles[0].design.lambda_rpm);
  ocp.set_input_bounds(Eigen::VectorXd::Constant(ocp.nu(), -f_max), Eigen::VectorXd::Constant(ocp.nu(), f_max));
  Eigen::VectorXd lo = Eigen::VectorXd::Constant(ocp.nx(), -std::numeric_limits<double>::infinity());
  Eigen::VectorXd hi = -lo;
  lo.segment<3>(3).setConstant(-0.4);
  hi.segment<3>(3).setConstant(0.4);
  ocp.set_state_bounds(lo, hi);
}

}  // namespace ocplab::testing
