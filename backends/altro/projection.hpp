#pragma once
// The active-set projection of ALTRO (thesis Sec. 4.3.4): from the AL-iLQR
// solution, Newton steps onto the manifold of the active constraints and the
// dynamics,
//
//   minimize 1/2 dy^T H dy   subject to   D dy = -d(y),
//
// with y = [u_0, dx_1, u_1, ..., dx_N] (tangent states, x_0 fixed but for its free
// components, which join y: a free-time problem's duration), d = the
// continuity defects Phi(x_k, u_k) (-) x_{k+1} and the active rows (equalities,
// violated inequalities and inequalities with a positive multiplier, held at 0),
// D their Jacobian, and H the diagonal of the Gauss-Newton cost Hessian (floored,
// so that the metric is positive definite).  dy = -H^-1 D^T nu with
// (D H^-1 D^T + beta I) nu = d: the matrix M = D H^-1/2 is sparse (N ndx dynamics
// rows, a handful of nonzeros each) and CHOLMOD factorizes M M^T + beta I.
// Each step is backtracked on the full c_max (defects and every constraint).
//
// The projection sees the solver through a ProjectionView only: the stage
// functions (costs, rows, dynamics; through them the problem) and the iterate it
// moves.  It keeps its own constraint values and active sets, and never touches
// the multipliers, penalties or gains of the AL-iLQR.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "backends/altro/stage_functions.hpp"

namespace ocplab::backends::altro {

/// What the projection reads and writes.
struct ProjectionView {
  StageFunctions& functions;  // of the problem the iterate belongs to
  Eigen::MatrixXd& x;         // states, nx x (N+1); x_0 is kept but for its free components
  Eigen::MatrixXd& w;         // inputs, nu x (N+1) (column N unused): no slacks
  bool verbose = false;       // one line per trial step on stdout
  /// Per stage (N + 1), shifts of the rows' values (box, general; >= 0): row c is
  /// projected as c - shift <= 0 (soft rows held at their accepted violation).  nullptr:
  /// none.
  const std::vector<RowValues>* shifts = nullptr;
};

struct ProjectionResult {
  bool ok = false;
  int iterations = 0;   // Newton steps (each one factorization)
  double c_max = 0.0;   // at the end
  std::string message;
};

class ActiveSetProjection {
 public:
  ActiveSetProjection();
  ~ActiveSetProjection();
  ActiveSetProjection(const ActiveSetProjection&) = delete;
  ActiveSetProjection& operator=(const ActiveSetProjection&) = delete;

  /// Projects the view's iterate until c_max <= tolerance or max_iterations steps.
  /// On failure the iterate is the last linearization point, or the start when the
  /// projection was too slow.
  ProjectionResult project(const ProjectionView& view, double tolerance, int max_iterations);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ocplab::backends::altro
