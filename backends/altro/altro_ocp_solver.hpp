#pragma once
// ALTRO as an OCP backend ("altro"): AL-iLQR with infeasible start and the
// active-set projection (backends/altro/altro_solver.hpp), on the same OCP and
// RK4 discretization as Ipopt's multiple shooting.
#include "backends/altro/altro_solver.hpp"
#include "backends/solver.hpp"

namespace ocplab::backends {

class AltroOcpSolver : public OcpSolver {
 public:
  /// Options (text, docs/altro.md): max_iterations_inner, max_iterations_outer,
  /// max_iterations_total, constraint_tolerance, cost_tolerance,
  /// cost_tolerance_intermediate, gradient_tolerance, penalty_initial,
  /// penalty_scaling, penalty_max, penalty_per_row, projection, projection_switch,
  /// max_projection_iterations, infeasible_start, slack_weight, slack_tolerance,
  /// max_time_s, substeps, verbose.  Errors name "<prefix>.<key>".
  explicit AltroOcpSolver(const SolverConfig& config);
  [[nodiscard]] std::string id() const override { return "altro"; }
  [[nodiscard]] Support supports(const core::Ocp& ocp) const override;
  /// Soft rows priced exactly in the augmented Lagrangian (capped multipliers, al_term).
  [[nodiscard]] bool handles_soft_constraints() const override { return true; }
  [[nodiscard]] const altro::AltroOptions& options() const { return options_; }

 protected:
  /// A warm start uses the previous result's inputs (rolled out from x_0, no
  /// slacks), multipliers and penalty when it came from altro and fits: an altro
  /// result's nlp.lambda holds AltroSolver::multipliers() followed by the final penalty.
  OcpResult do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) override;

 private:
  altro::AltroOptions options_;
};

}  // namespace ocplab::backends
