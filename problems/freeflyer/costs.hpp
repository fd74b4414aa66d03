#pragma once
// The thesis's cost functions on the free-flyer's state groups p, v, q, w
// (problems/freeflyer/freeflyer_model.hpp), built from core's generic
// TrackingResidual (core/costs.hpp).
#include "core/costs.hpp"
#include "core/ocp.hpp"

namespace ocplab::problems::freeflyer {

/// The thesis's NMPC cost (eq. 5.33): stage [p - p_ref, Delta Theta, u] with
/// weights (W_p, W_theta, W_u); terminal [p - p_ref, Delta Theta] with (W_pN, W_thetaN).
/// Terms "nmpc_stage" and "nmpc_terminal".
void add_nmpc_cost(core::Ocp& ocp, double w_p, double w_theta, double w_u, double w_p_terminal,
                   double w_theta_terminal);

/// ALTRO's LQR tracking cost (eqs. 5.36-5.39) towards the state reference: stage
/// Q_p on p and v, Q_theta on q and w, R on u; terminal the same times
/// `terminal_factor`.  `attitude` chooses raw quaternion components (as the
/// thesis) or Delta Theta.  Terms "lqr_stage" and "lqr_terminal".
void add_lqr_tracking_cost(core::Ocp& ocp, double q_p, double q_theta, double r, double terminal_factor,
                           core::AttitudeResidual attitude);

}  // namespace ocplab::problems::freeflyer
