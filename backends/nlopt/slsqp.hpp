#pragma once
// NLopt's SLSQP (Kraft's sequential least-squares QP, dense BFGS) over a core::Nlp.
//
// The NLP's sparse Jacobian is expanded to dense rows; rows with g_l = g_u are
// equality constraints, every finite side of the others an inequality
// (g - g_u <= 0, g_l - g <= 0).  SLSQP keeps an n x n quasi-Newton matrix and
// solves a dense least-squares QP per iteration (O(n^3)), so it is for small
// NLPs: the condensed (single-shooting) OCP of a short horizon.  It returns no
// multipliers; kkt is NaN in the summary.
#include <string>

#include "backends/nlp_summary.hpp"
#include "core/nlp.hpp"
#include "core/option_table.hpp"

namespace ocplab::backends::nlopt {

struct SlsqpOptions {
  int max_iter = 500;                 // major iterations (gradient evaluations), >= 1
  double ftol_rel = 1e-10;            // relative change of the objective, >= 0
  double xtol_rel = 1e-10;            // relative change of the variables, >= 0
  double constraint_tol = 1e-8;       // NLopt's per-constraint tolerance, > 0
  double constr_viol_tol = 1e-6;      // our c_max at the end must be below this for success, > 0
  double max_wall_time_s = 0.0;       // 0 = none
  int max_variables = 2000;           // larger NLPs are refused (memory n^2, time n^3 per iteration)
  /// Ceres-style check (slsqp_option_table()): false and *error = "<field>: <reason>".
  [[nodiscard]] bool is_valid(std::string* error) const;
};

/// The text options of nlopt-slsqp, by member name (docs/backends.md).
const core::OptionTable<SlsqpOptions>& slsqp_option_table();

/// Minimizes nlp from warm->z (when it fits) or nlp.initial_guess(), clamped into
/// the variable bounds.  `solution.z` receives the last point (multipliers empty).
/// Never throws for a bad problem; a failed evaluation ends with nan_detected.
NlpSummary solve_with_slsqp(core::Nlp& nlp, const SlsqpOptions& options, NlpSolution& solution,
                            const NlpSolution* warm = nullptr);

}  // namespace ocplab::backends::nlopt
