#pragma once
// Rigid-body point transforms (eqs. 4.36-4.38) on the free-flyer state
// x = [p, v, q, w] (13): position and velocity inertial, w in body axes.
#include <Eigen/Core>

namespace ocplab::problems::freeflyer {

/// The state of the body point at `offset` (body axes, relative to the point that
/// x describes): p_A = p_B + R r, v_A = v_B + R (w x r), same q and w.  With
/// offset = vehicle offset it gives a member's reference from the formation's
/// common point (Sec. 4.1.4); with -offset it maps a vehicle's measured state to
/// the formation CoM (Sec. 4.1.3).
Eigen::Matrix<double, 13, 1> transform_state_to_point(const Eigen::Matrix<double, 13, 1>& x,
                                                      const Eigen::Vector3d& offset);

/// a_A = a_B + alpha x r + w x (w x r) in inertial axes (eq. 4.38); w and alpha
/// given in body axes, r in body axes, R = R(q).
Eigen::Vector3d transform_acceleration_to_point(const Eigen::Vector3d& a_b, const Eigen::Matrix3d& r_q,
                                                const Eigen::Vector3d& w_body, const Eigen::Vector3d& alpha_body,
                                                const Eigen::Vector3d& offset);

}  // namespace ocplab::problems::freeflyer
