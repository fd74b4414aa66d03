#pragma once
// Ipopt (the interior-point NLP solver, Debian's 3.11.9 with MUMPS) over a core::Nlp.
//
// solve_with_ipopt() validates the options and the problem, runs Ipopt once and maps its
// ApplicationReturnStatus to core::Status through one table (map_ipopt_status).  It never
// throws for a bad problem or bad options (those are invalid_input), never prints at
// print_level 0, and keeps no state between calls: a failed solve does not affect the next.
// Ipopt solves are serialized process-wide (Ipopt 3.11 + sequential MUMPS keep global state);
// the Nlp callbacks must therefore not call solve_with_ipopt themselves.
#include <functional>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "backends/nlp_summary.hpp"
#include "core/nlp.hpp"
#include "core/status.hpp"

namespace ocplab::backends {

struct IpoptOptions {
  /// Ipopt's scaled overall optimality tolerance ("tol"), > 0.
  double tol = 1e-8;
  /// Absolute, unscaled max-norm constraint violation required for success ("constr_viol_tol"),
  /// > 0.  1e-6 rather than Ipopt's 1e-4: trajectory defects must stay an order below the
  /// C_max <= 1e-5 target of the offline planner, and Ipopt reaches it at no extra cost when
  /// tol = 1e-8.  success is additionally downgraded to acceptable if our own c_max at the
  /// returned point exceeds this value.
  double constr_viol_tol = 1e-6;
  /// Scaled tolerance for Ipopt's "acceptable" termination ("acceptable_tol"), > 0.
  double acceptable_tol = 1e-6;
  /// Constraint violation allowed at an acceptable point ("acceptable_constr_viol_tol"), > 0.
  /// Ipopt's default 1e-2 would let an "acceptable" trajectory carry centimetre defects.
  double acceptable_constr_viol_tol = 1e-4;
  /// Iteration limit ("max_iter"), >= 0.
  int max_iter = 3000;
  /// Time limit in seconds, 0 = none, >= 0.  Ipopt 3.11 only has a CPU-time limit
  /// ("max_cpu_time", process CPU time, set to this value); the adapter additionally checks the
  /// wall clock after every iteration and stops Ipopt when it is exceeded.  Either ends in
  /// StatusCode::timeout.
  double max_wall_time_s = 0.0;
  /// "mumps" only: the Debian build has no HSL (ma27/ma57/...), Pardiso or WSMP.
  std::string linear_solver = "mumps";
  /// "exact" or "limited-memory".  "exact" on an Nlp without has_hessian() falls back to
  /// limited-memory; the summary's status message says so.
  std::string hessian_approximation = "exact";
  /// Start from the multipliers of `warm` as well as its z (Ipopt's warm_start_init_point with
  /// bound and multiplier pushes of 1e-9 and mu_init 1e-6, which extra may override).  Without
  /// a warm point it has no effect.
  bool warm_start = false;
  /// Ipopt's print_level 0..12 to stdout; 0 prints nothing at all (no banner).
  int print_level = 0;
  /// Ipopt's derivative checker at the starting point before the solve: "none", "first-order",
  /// "second-order" or "only-second-order".  The result is NlpSummary::derivative_test_errors.
  std::string derivative_test = "none";
  /// Further Ipopt options, applied last, passed through verbatim; Ipopt validates name, type
  /// and value.  Names of the typed fields above (and "sb") are rejected: set the field.
  std::vector<std::pair<std::string, std::variant<int, double, std::string>>> extra;
  /// Called with every iteration's record (e.g. a progress line); exceptions it throws are ignored.
  std::function<void(const IterationRecord&)> progress;

  /// Ceres-style check: false and *error = "<field>: <reason>" for the first bad field (extra
  /// entries are checked against Ipopt's option registry: "extra[2]: ...").
  [[nodiscard]] bool is_valid(std::string* error) const;
};

/// Solves nlp with Ipopt.  The start is warm->z when warm is given and warm->z is not empty,
/// else nlp.initial_guess(); with options.warm_start the multipliers in warm (empty = zero)
/// are used too.  On return `solution` holds the last point Ipopt reported (also on failure,
/// when Ipopt got that far; empty vectors when it did not start).  Bound multipliers of fixed
/// variables (z_l == z_u, which Ipopt removes from the problem) are recovered from
/// stationarity at the returned point.
NlpSummary solve_with_ipopt(core::Nlp& nlp, const IpoptOptions& options, NlpSolution& solution,
                            const NlpSolution* warm = nullptr);

/// The table from Ipopt's ApplicationReturnStatus (native_code) to our taxonomy; the message is
/// "<Ipopt name>: <meaning>".  Unknown codes map to internal_error, never to success.
[[nodiscard]] core::Status map_ipopt_status(int native_code);

/// Every ApplicationReturnStatus value of Ipopt 3.11, in header order (for tests and docs).
[[nodiscard]] std::vector<int> ipopt_return_codes();

}  // namespace ocplab::backends
