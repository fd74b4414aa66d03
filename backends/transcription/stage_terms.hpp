#pragma once
// Evaluation of an OCP's per-stage cost terms and path constraints, with first
// and exact second derivatives: the pieces every transcription shares.
//
// Stage k < N uses the stage costs and (x_k, u_k); the terminal stage k = N uses
// the terminal costs and u = 0 (its input derivatives are dropped by callers).
// Hessian blocks are (nx + nu) square over z = [x; u].
#include <Eigen/Core>
#include <vector>

#include "core/ocp.hpp"

namespace ocplab::backends::transcription {

class StageTerms {
 public:
  explicit StageTerms(const core::Ocp& ocp);

  [[nodiscard]] const core::Ocp& ocp() const { return ocp_; }
  /// Rows of path constraints imposed at stage k.
  [[nodiscard]] int constraint_rows(int k) const { return rows_[static_cast<std::size_t>(k)]; }
  /// True when nx + nu allows exact (forward-over-forward) Hessians.
  [[nodiscard]] bool exact_hessian_available() const;

  [[nodiscard]] double cost(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                            const Eigen::Ref<const Eigen::VectorXd>& u) const;
  /// gx += d cost/dx, gu += d cost/du.
  void add_cost_gradient(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> gx, Eigen::Ref<Eigen::VectorXd> gu) const;
  /// h += sigma * d2 cost/dz2 (exact: 2 sum (J^T W J + sum_i w_i r_i d2 r_i)).
  void add_cost_hessian(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                        double sigma, Eigen::Ref<Eigen::MatrixXd> h) const;

  /// g (constraint_rows(k)) = the path constraints at stage k (<= 0 is feasible).
  void constraints(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                   Eigen::Ref<Eigen::VectorXd> g) const;
  /// Their Jacobians (rows x nx, rows x nu).
  void constraint_jacobian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                           const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::MatrixXd> jx,
                           Eigen::Ref<Eigen::MatrixXd> ju) const;
  /// h += sum_i lambda_i d2 g_i/dz2.
  void add_constraint_hessian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::VectorXd>& u,
                              const Eigen::Ref<const Eigen::VectorXd>& lambda, Eigen::Ref<Eigen::MatrixXd> h) const;

 private:
  [[nodiscard]] const std::vector<core::CostTerm>& costs_at(int k) const;
  const core::Ocp& ocp_;
  std::vector<int> rows_;
};

}  // namespace ocplab::backends::transcription
