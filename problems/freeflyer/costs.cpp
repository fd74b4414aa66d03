#include "problems/freeflyer/costs.hpp"

#include <vector>

namespace ocplab::problems::freeflyer {

using core::AttitudeResidual;
using core::ResidualSegment;

void add_nmpc_cost(core::Ocp& ocp, double w_p, double w_theta, double w_u, double w_p_terminal,
                   double w_theta_terminal) {
  const core::Model& m = ocp.model();
  ocp.add_stage_cost(core::tracking_cost(
      m, "nmpc_stage", {{"p", w_p}, {"q", w_theta, AttitudeResidual::dtheta}, {"u", w_u}}));
  ocp.add_terminal_cost(core::tracking_cost(
      m, "nmpc_terminal", {{"p", w_p_terminal}, {"q", w_theta_terminal, AttitudeResidual::dtheta}}));
}

void add_lqr_tracking_cost(core::Ocp& ocp, double q_p, double q_theta, double r, double terminal_factor,
                           AttitudeResidual attitude) {
  const core::Model& m = ocp.model();
  const std::vector<ResidualSegment> state = {{"p", q_p}, {"v", q_p}, {"q", q_theta, attitude}, {"w", q_theta}};
  std::vector<ResidualSegment> stage = state;
  stage.push_back({"u", r});
  ocp.add_stage_cost(core::tracking_cost(m, "lqr_stage", stage));
  std::vector<ResidualSegment> terminal = state;
  for (ResidualSegment& s : terminal) s.weight *= terminal_factor;
  ocp.add_terminal_cost(core::tracking_cost(m, "lqr_terminal", terminal));
}

}  // namespace ocplab::problems::freeflyer
