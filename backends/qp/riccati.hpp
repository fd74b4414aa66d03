#pragma once
// The Riccati recursion of the equality-constrained LQ problem that is the core
// of every structured QP step:
//
//   minimize  sum_k 1/2 [x;u]^T [Q S^T; S R] [x;u] + q^T x + r^T u
//   subject to x_0 given,  x_{k+1} = A_k x_k + B_k u_k + b_k.
//
// The Hessian blocks (Q, S, R here, not the QP's: callers add barrier or
// regularization terms) enter factorize(), which
// costs O(N (nx + nu)^3); the gradients and defects enter
// backward_vectors(), O(N (nx + nu)^2); x_0 enters only forward(), a sweep of
// matrix-vector products.  Nothing allocates after setup().
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "backends/qp/ocp_qp.hpp"

namespace ocplab::qp {

class Riccati {
 public:
  void setup(const OcpQpDims& dims);
  [[nodiscard]] const OcpQpDims& dims() const { return dims_; }

  // Inputs of factorize(), sized by setup(): the effective Hessian blocks.
  // (Active bounds as equalities: ActiveSetRiccati.)
  std::vector<Eigen::MatrixXd> Q, S, R;
  // Inputs of backward_vectors(): effective gradients and defects (k < N).
  std::vector<Eigen::VectorXd> q, r, b;

  /// Factorizes with qp's A and B.  False when a reduced input Hessian is not
  /// positive definite (the LQ problem has no unique minimizer).
  bool factorize(const OcpQp& qp);
  /// The affine parts of the feedback laws u_k = K_k x_k + k_k.
  void backward_vectors(const OcpQp& qp);
  /// x_0 = x0, then u_k = K x_k + k, x_{k+1} = A x + B u + b (this->b); pi_k = P_{k+1} x_{k+1} + p_{k+1}.
  void forward(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, std::vector<Eigen::VectorXd>& x,
               std::vector<Eigen::VectorXd>& u, std::vector<Eigen::VectorXd>* pi) const;
  /// u_0 = K_0 x0 + k_0 alone (the feedback control).
  void first_input(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0) const;

 private:
  OcpQpDims dims_;
  std::vector<Eigen::MatrixXd> P_, K_, Hux_, Huu_, L_, PA_, PB_;
  std::vector<Eigen::VectorXd> p_, k_;
  Eigen::VectorXd t1_, t2_, hu_;
};

}  // namespace ocplab::qp
