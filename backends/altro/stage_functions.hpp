#pragma once
// The functions of an AltroProblem's stages at any point: costs (Gauss-Newton
// expansion over the tangent space), constraint rows, and the RK4 dynamics with
// their tangent-space Jacobians.  They hold no state of the algorithm (no
// multipliers, no iterate), only their own scratch buffers, so that the AL-iLQR
// (AltroSolver) and the projection (ActiveSetProjection) evaluate the same
// functions.  Nothing here allocates after construction, except the goal's
// quaternion rows (transcription::StageTerms).
#include <Eigen/Core>
#include <vector>

#include "backends/altro/altro_problem.hpp"
#include "integrators/rk4.hpp"

namespace ocplab::backends::altro {

/// A stage's constraint values at one point: box rows, then general rows.
struct RowValues {
  Eigen::VectorXd box, gen;
};

class StageFunctions {
 public:
  /// The problem must outlive the functions.
  StageFunctions(const AltroProblem& problem, const integrators::Rk4Options& rk4);

  [[nodiscard]] const AltroProblem& problem() const { return problem_; }

  /// Stage k's cost at (x, w) (w: the inputs first; k = N: the terminal cost, w ignored).
  double cost(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w);
  /// Gauss-Newton cost Hessian h and gradient g of stage k over z = [dx; w]; the
  /// entries beyond [dx; u] (slacks) are zero.
  void cost_expansion(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w,
                      Eigen::Ref<Eigen::MatrixXd> h, Eigen::Ref<Eigen::VectorXd> g);

  /// Values of stage k's box rows at (x, w).
  void box_values(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w,
                  Eigen::Ref<Eigen::VectorXd> c) const;
  /// Values (and, with jac, Jacobians over z, general_rows(k) x nz) of stage k's
  /// general rows at (x, w).
  void general_constraints(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                           const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> c,
                           Eigen::MatrixXd* jac);
  /// Box and general row values of stage k at (x, w).
  void row_values(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w,
                  RowValues& c);
  /// Largest violation of stage k's rows with values c.
  [[nodiscard]] double max_violation(int k, const RowValues& c) const;

  /// Phi_k(x, u); the reference stays valid until the next step.
  const Eigen::VectorXd& step(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::VectorXd>& u);
  /// Phi_k(x, u) and its sensitivities, kept for tangent_jacobians().
  const Eigen::VectorXd& step_with_jacobians(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                             const Eigen::Ref<const Eigen::VectorXd>& u);
  /// The last step_with_jacobians' A = E+(at) dPhi/dx E(x) and B = E+(at) dPhi/du.
  void tangent_jacobians(const Eigen::Ref<const Eigen::VectorXd>& at, Eigen::Ref<Eigen::MatrixXd> a,
                         Eigen::Ref<Eigen::MatrixXd> b) const;
  /// Largest dynamics defect |Phi(x_k, u_k) (-) x_{k+1}| (tangent, inf-norm) of a
  /// trajectory (x: nx x (N+1), inputs in the first nu rows of w), x_0 included (its
  /// fixed components against the initial state, its free ones against their ranges).
  double max_defect(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w);

 private:
  /// One least-squares cost term r^T W r with its buffers.
  struct CostBuffers {
    const core::CostTerm* cost = nullptr;
    Eigen::VectorXd r, wr;            // residual, 2 W r
    Eigen::MatrixXd jx, ju, jxt;      // ambient and tangent state Jacobians
    Eigen::MatrixXd wjxt, wju;        // 2 W J (tangent state, input)
  };
  /// The inputs of stage k: w's first nu entries, zeros at k = N.
  [[nodiscard]] Eigen::Ref<const Eigen::VectorXd> stage_inputs(int k, const Eigen::Ref<const Eigen::VectorXd>& w) const;

  const AltroProblem& problem_;
  integrators::Rk4 rk4_;
  std::vector<CostBuffers> stage_costs_, terminal_costs_;
  Eigen::VectorXd zero_u_, phi_, dx_, x0_;
  Eigen::MatrixXd fx_, fu_, fx_tangent_, jgx_, jgu_;
};

}  // namespace ocplab::backends::altro
