#pragma once
// Every mutable array of AltroSolver, sized once: per stage the AL state of the
// rows (values, multipliers, penalties), and per phase (feasible: w = u; infeasible
// start: w = [u; s] with slack inputs s in the tangent space) the iterate, the
// expansions, the gains and the temporaries of the Riccati recursion.  The
// feasible phase is sized at construction, the infeasible one when it is first
// entered; switching phases selects one, it never resizes.  Nothing in an iLQR
// iteration allocates.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <optional>
#include <vector>

#include "backends/altro/altro_problem.hpp"
#include "backends/altro/stage_functions.hpp"

namespace ocplab::backends::altro {

/// The per-stage Gauss-Newton expansion of the augmented Lagrangian over
/// z = [dx (ndx); w (nw)] (w = input, then slacks in the infeasible phase) and
/// the tangent-space dynamics dx_{k+1} = A dx_k + B w_k.
struct StageExpansion {
  Eigen::MatrixXd hzz;  // (ndx + nw) square
  Eigen::VectorXd gz;   // ndx + nw
  Eigen::MatrixXd a, b;  // ndx x ndx, ndx x nw (k < N)
};

/// The AL state of stage k's rows: their values at the last evaluated point, their
/// multipliers and penalties; the slack rows s_k = 0 (k < N, infeasible phase) have
/// values and multipliers here and share the solver's slack penalty.
struct StageRows {
  RowValues c;
  Eigen::VectorXd lam_box, lam_gen;
  Eigen::VectorXd mu_box, mu_gen;  // per-row penalties
  Eigen::VectorXd c_slack, lam_slack;  // ndx (k < N), empty at k = N
};

/// What the backward pass writes for stage k in one phase.
struct StageFactors {
  StageExpansion e;
  Eigen::MatrixXd k;        // nw x ndx gains
  Eigen::VectorXd d;        // nw feedforward
  Eigen::MatrixXd jac_gen;  // general rows' Jacobian over z (rows x nz)
};

/// The temporaries of the Riccati recursion.
struct RiccatiBuffers {
  Eigen::VectorXd vx, qx, qu, quu_d;
  Eigen::MatrixXd vxx, qxx, quu, qux, btv, atv, quu_reg;
  Eigen::LLT<Eigen::MatrixXd> llt;
};

/// The iterate and the line search's trial point: x nx x (N+1), w nw x (N+1)
/// (column N of w unused zeros).
struct Iterate {
  Eigen::MatrixXd x, w, x_trial, w_trial;
};

/// The backward pass's step of x_0's free components (AltroProblem::free_initial(), m
/// of them): the Newton step of the value function V_0 on them, held in their ranges and
/// in a trust region.
struct InitialStep {
  Eigen::VectorXd step, gradient;  // m
  Eigen::MatrixXd hessian;         // m x m
  Eigen::LLT<Eigen::MatrixXd> llt;
};

/// The buffers whose size depends on nw.
struct PhaseWorkspace {
  PhaseWorkspace(const AltroProblem& problem, int width);  // nw = width
  int nw;
  Iterate iterate;
  std::vector<StageFactors> stages;
  RiccatiBuffers riccati;
  InitialStep initial;
};

struct AltroWorkspace {
  explicit AltroWorkspace(const AltroProblem& problem);
  /// The feasible phase (slacks = false) or the infeasible one, sized on first use.
  PhaseWorkspace& phase(bool slacks);

  const AltroProblem& problem;
  std::vector<StageRows> rows;
  Eigen::VectorXd dx;  // ndx
  PhaseWorkspace feasible;
  std::optional<PhaseWorkspace> infeasible;
};

}  // namespace ocplab::backends::altro
