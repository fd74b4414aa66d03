#pragma once
// Small dense helpers shared by the QP solvers (allocation-free).
#include <Eigen/Core>

namespace ocplab::qp {

/// (P + P^T) / 2 in place (an Eigen expression would need a temporary).
inline void symmetrize(Eigen::MatrixXd& p) {
  for (Eigen::Index j = 0; j < p.cols(); ++j)
    for (Eigen::Index i = j + 1; i < p.rows(); ++i) p(i, j) = p(j, i) = 0.5 * (p(i, j) + p(j, i));
}

}  // namespace ocplab::qp
