#pragma once
// Result types shared by the general-purpose NLP backends (Ipopt, NLopt) that consume a
// core::Nlp: a Ceres-style summary, the primal-dual solution, and the constraint-violation
// measure every backend reports as c_max.
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/nlp.hpp"
#include "core/status.hpp"

namespace ocplab::backends {

/// One record per iteration, as the solver reports it at the end of the iteration.
struct IterationRecord {
  int iteration = 0;                  // 0 = the starting point
  double objective = 0.0;             // unscaled f at the iterate
  double primal_infeasibility = 0.0;  // solver's max-norm constraint violation
  double dual_infeasibility = 0.0;    // solver's max-norm stationarity residual
  double mu = 0.0;                    // barrier parameter (0 for non-interior-point solvers)
  int line_search_trials = 0;         // backtracking trials of the step that led here
  double alpha_primal = 0.0;          // primal step length of the step that led here
  bool restoration = false;           // iterate belongs to a feasibility-restoration phase
  double time_s = 0.0;                // wall time since the solve started
};

/// What a solve did and how well it ended.  cost, c_max and kkt are NaN when unknown.
struct NlpSummary {
  core::Status status;
  std::string backend = "ipopt";
  int iterations = 0;
  double cost = std::numeric_limits<double>::quiet_NaN();  // f at the returned z
  /// Largest violation of g_l <= g <= g_u and z_l <= z <= z_u at the returned z, evaluated
  /// by us from the returned point (max_constraint_violation below), unscaled.
  double c_max = std::numeric_limits<double>::quiet_NaN();
  /// Soft constraints (core::SoftPenalty): the largest violation a soft row accepted at the
  /// returned point (its slack), 0 without soft constraints.  c_max leaves soft rows out
  /// (they hold at their slack), and cost includes their penalty l1 v + l2/2 v^2.
  double max_slack = 0.0;
  /// max(dual infeasibility, complementarity) as the solver computed them, unscaled.
  double kkt = std::numeric_limits<double>::quiet_NaN();
  double dual_infeasibility = std::numeric_limits<double>::quiet_NaN();
  double complementarity = std::numeric_limits<double>::quiet_NaN();
  std::string hessian_approximation;  // what was used ("exact" or "limited-memory")
  double solve_time_s = 0.0;          // wall time of the whole call
  double function_time_s = 0.0;       // wall time inside objective() and constraints()
  double derivative_time_s = 0.0;     // wall time inside gradient(), jacobian(), hessian()
  int function_evaluations = 0;       // calls of objective() + constraints()
  int derivative_evaluations = 0;     // calls of gradient() + jacobian() + hessian()
  /// Augmented-Lagrangian outer iterations and projection steps (altro; -1 for other backends).
  int outer_iterations = -1;
  int projection_iterations = -1;
  /// Errors found by the backend's own derivative checker; -1 when it did not run.
  int derivative_test_errors = -1;
  std::string derivative_test_output;  // the checker's report (flagged entries only)
  std::vector<IterationRecord> iteration_log;

  /// One line: "ipopt: success, 9 iterations, cost 17.014, c_max 1e-10, kkt 3e-9, 0.004 s".
  [[nodiscard]] std::string brief_report() const;
  /// Several lines for humans: status and message, residuals, times, evaluation counts.
  [[nodiscard]] std::string full_report() const;
};

/// A primal-dual point of
///   minimize f(z)  s.t.  z_l <= z <= z_u,  g_l <= g(z) <= g_u
/// with the Lagrangian convention
///   grad f(z) + J(z)^T lambda - z_lower_multipliers + z_upper_multipliers = 0,
/// bound multipliers >= 0 and zero for absent (infinite) bounds; lambda_i >= 0 when g_i is held
/// at its upper bound g_u, <= 0 at its lower bound g_l (the Hessian callback receives the same
/// sign convention: sigma * d2f + sum_i lambda_i d2g_i).
struct NlpSolution {
  std::vector<double> z;
  std::vector<double> lambda;               // size num_constraints()
  std::vector<double> z_lower_multipliers;  // size num_variables()
  std::vector<double> z_upper_multipliers;  // size num_variables()
};

/// max over i of max(0, z_l_i - z_i, z_i - z_u_i) and over j of max(0, g_l_j - g_j, g_j - g_u_j),
/// infinite bounds ignored; NaN if any z_i or g_j is not finite.  0 for an empty problem.
/// Sizes: z.size() == nlp.num_variables(), g.size() == nlp.num_constraints().
[[nodiscard]] double max_constraint_violation(const core::Nlp& nlp, std::span<const double> z,
                                              std::span<const double> g);

/// Same measure from explicit bounds (all spans of matching sizes).
[[nodiscard]] double max_constraint_violation(
    std::span<const double> z, std::span<const double> z_l, std::span<const double> z_u,
    std::span<const double> g, std::span<const double> g_l, std::span<const double> g_u);

}  // namespace ocplab::backends
