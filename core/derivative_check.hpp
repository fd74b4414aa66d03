#pragma once
// Checks analytic (AD) Jacobians against central finite differences.  Inputs
// with unit-quaternion slices are perturbed in the tangent space (x (+) h e_k),
// so the analytic Jacobian is compared in tangent coordinates: J_ambient E(x).
#include <Eigen/Core>
#include <functional>
#include <span>
#include <string>

#include "core/model.hpp"

namespace ocplab::core {

struct DerivativeCheckOptions {
  double step = 1e-6;     // finite-difference step h (central differences)
  double tolerance = 1e-6;  // on |J - J_fd| / max(|J_fd|, scale)
  double scale = 1.0;     // floor of the denominator, so near-zero entries are compared absolutely
};

struct DerivativeCheckResult {
  double max_error = 0.0;  // largest scaled difference
  int row = -1;            // where it occurred
  int col = -1;
  double analytic = 0.0;
  double numeric = 0.0;
  bool ok = true;
  [[nodiscard]] std::string report() const;
};

/// Compares `jacobian_tangent` (m x ndx) with central differences of f around x,
/// perturbing x in the tangent space of its quaternion slices.
DerivativeCheckResult check_jacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                     const Eigen::VectorXd& x, const Eigen::MatrixXd& jacobian_tangent,
                                     std::span<const int> quaternion_offsets,
                                     const DerivativeCheckOptions& options = {});

/// Checks Model::jacobian (fx on the tangent space, and fu) at (x, u, p).
DerivativeCheckResult check_model_jacobian(const Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& u,
                                           std::span<const double> p, const DerivativeCheckOptions& options = {});

}  // namespace ocplab::core
