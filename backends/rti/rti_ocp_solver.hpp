#pragma once
// The RTI-SQP iterated to convergence as an OCP backend ("rti"), so that the
// converged answer of the online scheme can be compared with the offline
// backends on the same problem (ocplab plan --backend rti).
#include "backends/rti/rti_sqp.hpp"
#include "backends/solver.hpp"

namespace ocplab::backends {

class RtiOcpSolver : public OcpSolver {
 public:
  /// Options (text): rti::rti_option_table() (docs/options.md).
  explicit RtiOcpSolver(const SolverConfig& config);
  [[nodiscard]] std::string id() const override { return "rti"; }
  [[nodiscard]] Support supports(const core::Ocp& ocp) const override;
  /// Soft rows go into the QP with their prices (both QP solvers price them).
  [[nodiscard]] bool handles_soft_constraints() const override { return true; }
  [[nodiscard]] const rti::RtiOptions& options() const { return options_; }

 protected:
  OcpResult do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) override;

 private:
  rti::RtiOptions options_;
  std::function<void(const IterationRecord&)> progress_;
};

}  // namespace ocplab::backends
