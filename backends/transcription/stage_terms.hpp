#pragma once
// Evaluation of an OCP's per-stage cost terms and path constraints, with first
// and exact second derivatives: the pieces every transcription shares.
//
// Stage k < N uses the stage costs and (x_k, u_k); the terminal stage k = N uses
// the terminal costs and u = 0 (its input derivatives are dropped by callers).
// Hessian blocks are (nx + nu) square over z = [x; u].
#include <Eigen/Core>
#include <memory>
#include <span>
#include <vector>

#include "core/ocp.hpp"

namespace ocplab::backends::transcription {

class StageTerms {
 public:
  explicit StageTerms(const core::Ocp& ocp);

  [[nodiscard]] const core::Ocp& ocp() const { return ocp_; }
  /// Rows of path constraints imposed at stage k.
  [[nodiscard]] int constraint_rows(int k) const { return rows_[static_cast<std::size_t>(k)]; }
  /// The soft price of path row `row` (0 .. constraint_rows(k) - 1) of stage k, nullptr when hard.
  [[nodiscard]] const core::SoftPenalty* row_soft(int k, int row) const {
    return soft_[static_cast<std::size_t>(k)][static_cast<std::size_t>(row)];
  }
  /// The soft price of x_k[i]'s bounds (k >= 1), nullptr when hard: the OCP's
  /// state-bound price, except for goal components of x_N (held by the goal).
  [[nodiscard]] const core::SoftPenalty* state_bound_soft(int k, int i) const;
  /// Goal handling.  Goal components of vector groups are fixed through the
  /// variable bounds of x_N (fixed_by_goal).  A goal on a unit quaternion is
  /// imposed as Delta Theta(q_N, q_goal) = 0 instead (3 equality rows per
  /// quaternion): fixing all four components would duplicate the unit norm that
  /// the dynamics preserve, and the constraint Jacobian would lose rank.
  [[nodiscard]] bool fixed_by_goal(int i) const;
  [[nodiscard]] int goal_rows() const { return goal_residual_ ? goal_residual_->size() : 0; }
  void goal_constraints(const Eigen::Ref<const Eigen::VectorXd>& x_n, Eigen::Ref<Eigen::VectorXd> g) const;
  void goal_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x_n, Eigen::Ref<Eigen::MatrixXd> jx) const;
  /// h (nx + nu square, input block untouched) += sum_i lambda_i d2 goal_i/dx2.
  void add_goal_hessian(const Eigen::Ref<const Eigen::VectorXd>& x_n, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                        Eigen::Ref<Eigen::MatrixXd> h) const;

  /// Constraint bounds of a transcription whose stage k < N starts at
  /// row_of_stage[k] with `defect_rows` equality rows, followed by the stage's
  /// path rows (-inf, 0]; the goal rows (0, 0) are the last goal_rows() rows.
  void fill_row_bounds(const std::vector<int>& row_of_stage, int defect_rows, std::span<double> g_l,
                       std::span<double> g_u) const;

  /// True when nx + nu allows exact (forward-over-forward) Hessians.
  [[nodiscard]] bool exact_hessian_available() const;

  [[nodiscard]] double cost(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                            const Eigen::Ref<const Eigen::VectorXd>& u) const;
  /// gx += d cost/dx, gu += d cost/du.
  void add_cost_gradient(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         Eigen::Ref<Eigen::VectorXd> gx, Eigen::Ref<Eigen::VectorXd> gu) const;
  /// h += sigma * d2 cost/dz2: exact, 2 sum (J^T W J + sum_i w_i r_i d2 r_i), or
  /// with gauss_newton only 2 sum J^T W J.
  void add_cost_hessian(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                        double sigma, Eigen::Ref<Eigen::MatrixXd> h, bool gauss_newton = false) const;

  /// g (constraint_rows(k)) = the path constraints at stage k (<= 0 is feasible).
  void constraints(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                   Eigen::Ref<Eigen::VectorXd> g) const;
  /// Their Jacobians (rows x nx, rows x nu).
  void constraint_jacobian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                           const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::MatrixXd> jx,
                           Eigen::Ref<Eigen::MatrixXd> ju) const;
  /// Writes the path-constraint Jacobian of stage k into values from index v, row
  /// by row over [x u] (k < N) or x only (k = N), the order of the transcriptions'
  /// sparsity patterns; returns the index after the last value written.
  std::size_t write_constraint_jacobian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                        const Eigen::Ref<const Eigen::VectorXd>& u, std::span<double> values,
                                        std::size_t v) const;
  /// The same for the goal rows (dense over x_N).
  std::size_t write_goal_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x_n, std::span<double> values,
                                  std::size_t v) const;
  /// h += sum_i lambda_i d2 g_i/dz2.
  void add_constraint_hessian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::VectorXd>& u,
                              const Eigen::Ref<const Eigen::VectorXd>& lambda, Eigen::Ref<Eigen::MatrixXd> h) const;

 private:
  [[nodiscard]] const std::vector<core::CostTerm>& costs_at(int k) const;
  const core::Ocp& ocp_;
  std::vector<int> rows_;
  std::vector<std::vector<const core::SoftPenalty*>> soft_;  // per stage, per path row
  std::vector<bool> quaternion_goal_;            // per state component: goal imposed by goal rows
  std::shared_ptr<core::VectorFunction> goal_residual_;  // Delta Theta of the goal's quaternions
  std::vector<double> goal_data_;                // [goal state; zero input]
};

}  // namespace ocplab::backends::transcription
