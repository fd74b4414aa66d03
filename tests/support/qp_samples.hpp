#pragma once
// Random stage-wise QPs for the QP solver tests, feasible by construction.
//
// The dynamics are A = I + small random (spectral radius near 1) and random B;
// every stage Hessian [Q S^T; S R] is symmetric positive definite.  A reference
// trajectory (xbar, ubar) is simulated from x0 and every bound and general row
// is placed around it with a random positive margin (lower = upper for the
// equality rows), so the reference is feasible.  With `active`, the gradients
// make the unconstrained minimizer a different dynamically feasible trajectory
// that violates bounds, so constraints are active at the solution.  The same
// dims, seed and options always give the same QP.
#include "backends/qp/ocp_qp.hpp"

namespace ocplab::testing {

struct RandomQpOptions {
  double bound_fraction = 0.6;     // fraction of the x (k >= 1) and u components with finite bounds
  bool two_sided = true;           // bounded components get both bounds (else one, chosen at random)
  bool active = true;              // the unconstrained minimizer violates bounds
  double equality_fraction = 0.0;  // fraction of the general rows with lg == ug
};

qp::OcpQp random_feasible_qp(const qp::OcpQpDims& dims, unsigned seed, const RandomQpOptions& opt = {});

}  // namespace ocplab::testing
