#pragma once
// NLopt's SLSQP as an OCP backend ("nlopt-slsqp"): by default on the condensed
// (single-shooting) NLP over the inputs, for small problems such as an NMPC
// horizon; multiple shooting and collocation are accepted too (SLSQP treats
// their sparse Jacobians as dense).
#include "backends/nlopt/slsqp.hpp"
#include "backends/solver.hpp"

namespace ocplab::backends {

class SlsqpOcpSolver : public OcpSolver {
 public:
  /// Options (text): max_iter, ftol_rel, xtol_rel, constraint_tol,
  /// constr_viol_tol, max_wall_time_s, max_variables (SlsqpOptions), substeps
  /// (RK4 steps per interval).  Errors name "<prefix>.<key>".  The transcription
  /// is config.transcription ("" or single_shooting = the condensed NLP).
  explicit SlsqpOcpSolver(const SolverConfig& config);
  [[nodiscard]] std::string id() const override { return "nlopt-slsqp"; }
  [[nodiscard]] Support supports(const core::Ocp& ocp) const override;
  /// Soft constraints as slack variables (transcription::SoftTranscription), counted in max_variables.
  [[nodiscard]] bool handles_soft_constraints() const override { return true; }
  [[nodiscard]] std::string transcription() const override { return transcription_; }
  [[nodiscard]] const nlopt::SlsqpOptions& options() const { return options_; }

 protected:
  /// A warm start reuses the previous result's variables when it came from the same transcription.
  OcpResult do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) override;

 private:
  nlopt::SlsqpOptions options_;
  std::string transcription_;
  std::function<void(const IterationRecord&)> progress_;
};

}  // namespace ocplab::backends
