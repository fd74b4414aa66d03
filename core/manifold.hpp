#pragma once
// The state manifold: vectors with unit-quaternion slices.  x (+) dx moves along
// the manifold (quaternion slices by q (x) exp(dq), others additively), so
// dx has ndx = nx - (number of quaternions) components.
#include <Eigen/Core>
#include <span>

namespace ocplab::core {

/// x (+) dx.
Eigen::VectorXd state_plus(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& dx,
                           std::span<const int> quaternion_offsets);
/// x1 (-) x2, such that x2 (+) (x1 (-) x2) = x1.
Eigen::VectorXd state_minus(const Eigen::Ref<const Eigen::VectorXd>& x1, const Eigen::Ref<const Eigen::VectorXd>& x2,
                            std::span<const int> quaternion_offsets);
/// E(x) = d(x (+) dx)/d(dx) at dx = 0 (nx x ndx); a quaternion block is 0.5 q (x) [0, I].
Eigen::MatrixXd tangent_basis(const Eigen::Ref<const Eigen::VectorXd>& x, std::span<const int> quaternion_offsets);
/// Renormalizes every quaternion slice in place.
void normalize_quaternions(Eigen::Ref<Eigen::VectorXd> x, std::span<const int> quaternion_offsets);

}  // namespace ocplab::core
