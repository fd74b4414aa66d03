#pragma once
// Checks a core::Nlp's derivatives and sparsity structures against central
// finite differences, for transcription and solver tests.
//
// At a point z with multipliers lambda and objective factor sigma it compares
//   - gradient()                 with central differences of objective(),
//   - jacobian() (scattered through jacobian_structure(), duplicates summed)
//     with central differences of constraints(), over the whole dense matrix, so
//     an entry missing from the structure shows up as a mismatch,
//   - hessian() (lower triangle, through hessian_structure()) with central
//     differences of the Lagrangian gradient sigma * grad f + J^T lambda
//     (symmetrized), when the NLP has a Hessian,
// each as the largest scaled error |analytic - numeric| / max(|numeric|, scale)
// and where it occurs.  It also validates the structures: indices in range,
// the Hessian lower-triangular, no duplicate entries.
#include <span>
#include <string>
#include <vector>

#include "core/nlp.hpp"

namespace ocplab::testing {

struct NlpCheckOptions {
  double step = 1e-6;       // central-difference step h, times max(1, |z_j|)
  double scale = 1.0;       // floor of the error's denominator
  double tolerance = 1e-6;  // on the scaled errors, for ok()
  bool check_hessian = true;  // (only when nlp.has_hessian())
};

/// The largest scaled error of one derivative and where it occurred.
struct EntryMismatch {
  double error = 0.0;
  int row = -1;  // gradient: the variable; Jacobian: the constraint; Hessian: row >= col
  int col = -1;  // gradient: -1
  double analytic = 0.0;
  double numeric = 0.0;
  [[nodiscard]] std::string describe(const std::string& what) const;
};

struct NlpCheckResult {
  bool evaluated = true;                   // every evaluation call returned true
  std::vector<std::string> failures;       // which evaluation calls failed
  std::vector<std::string> structure_errors;
  EntryMismatch gradient;
  EntryMismatch jacobian;
  EntryMismatch hessian;
  bool hessian_checked = false;
  double tolerance = 1e-6;

  [[nodiscard]] double max_error() const;
  /// Evaluations succeeded, structures valid and every error <= tolerance.
  [[nodiscard]] bool ok() const;
  [[nodiscard]] std::string report() const;
};

/// Structure problems (empty when valid): row/column array sizes, indices out of
/// range, Hessian entries above the diagonal, duplicate entries.  The Hessian
/// structure is checked only when nlp.has_hessian().
std::vector<std::string> check_nlp_structures(const core::Nlp& nlp);

/// The full check at z (num_variables()) with lambda (num_constraints()).
NlpCheckResult check_nlp(core::Nlp& nlp, std::span<const double> z, std::span<const double> lambda, double sigma,
                         const NlpCheckOptions& options = {});

}  // namespace ocplab::testing
