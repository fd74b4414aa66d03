#pragma once
// Small dense kernels of the hot paths (allocation-free): products of the QP layer's
// blocks with the free-flyer's shapes compiled in fixed sizes, symmetrization, and a
// vectorized finiteness test.
//
// Products: Eigen sends every product whose dimensions sum to 20 or more through its
// GEMM (packing both operands into panels), fixed-size or not: on 12 x 12 blocks that
// costs about as much as the arithmetic.  gemm_nn / gemm_tn run the common shapes
// (every dimension 6 or 12: the tangent state of one rigid body, 6 or 12 inputs) as
// fixed-size coefficient-based products (unrolled, vectorized, no packing), and every
// other shape through Eigen's ordinary product, so any model family gets the same
// results; tests prove the two paths equal.
#include <Eigen/Core>

namespace ocplab::core {


/// c = a b (add false) or c += a b (add true); c must not alias a or b.
void gemm_nn(Eigen::MatrixXd& c, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool add);
/// c = a^T b (add false) or c += a^T b (add true); c must not alias a or b.
void gemm_tn(Eigen::MatrixXd& c, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool add);
/// y = a x (add false) or y += a x (add true); y must not alias x.
void gemv_n(Eigen::Ref<Eigen::VectorXd> y, const Eigen::MatrixXd& a, const Eigen::Ref<const Eigen::VectorXd>& x, bool add);
/// y = a^T x (add false) or y += a^T x (add true); y must not alias x.
void gemv_t(Eigen::Ref<Eigen::VectorXd> y, const Eigen::MatrixXd& a, const Eigen::Ref<const Eigen::VectorXd>& x, bool add);
/// Whether gemm_nn / gemm_tn would take a fixed-size kernel for c (m x n) with inner dimension k.
[[nodiscard]] bool gemm_has_fixed_kernel(Eigen::Index m, Eigen::Index n, Eigen::Index k);
/// Off: every product and solve here through Eigen's ordinary code (the tests' reference path).
void set_fixed_size_gemm(bool enabled);

/// x = (L L^T)^-1 x in place for every column of x (L lower triangular, n x n, the
/// Cholesky factor in the lower triangle of l; x n x m): forward and back substitution,
/// compiled in fixed size for n = 6 and 12, Eigen's triangular solves otherwise.
/// (x may be a vector or a block with an outer stride.)
void cholesky_solve_in_place(const Eigen::MatrixXd& l, Eigen::Ref<Eigen::MatrixXd> x);


/// (P + P^T) / 2 in place (an Eigen expression would need a temporary).
inline void symmetrize(Eigen::MatrixXd& p) {
  for (Eigen::Index j = 0; j < p.cols(); ++j)
    for (Eigen::Index i = j + 1; i < p.rows(); ++i) p(i, j) = p(j, i) = 0.5 * (p(i, j) + p(j, i));
}

/// Every coefficient finite: one vectorized sum of m * 0 (0 when finite, NaN when a
/// coefficient is NaN or infinite) instead of Eigen's element-wise allFinite().
template <class Derived>
[[nodiscard]] bool all_finite(const Eigen::DenseBase<Derived>& m) {
  return (m.derived().array() * 0.0).sum() == 0.0;
}

}  // namespace ocplab::core
