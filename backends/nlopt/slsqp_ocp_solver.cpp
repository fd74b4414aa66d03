#include "backends/nlopt/slsqp_ocp_solver.hpp"

#include "backends/transcription/transcription.hpp"
#include "core/transcription_kind.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {

SlsqpOcpSolver::SlsqpOcpSolver(const SolverConfig& config)
    : transcription_(config.transcription.empty()
                         ? "single_shooting"
                         : core::transcription_table().canonical("transcription", config.transcription)),
      progress_(config.progress) {
  nlopt::slsqp_option_table().set_all(options_, config.options, config.option_prefix);
  core::require_valid(config.option_prefix, options_);
}

Support SlsqpOcpSolver::supports(const core::Ocp& ocp) const {
  if (const Support free = OcpSolver::supports(ocp); !free.ok) return free;
  const int inputs = ocp.horizon() * ocp.nu();
  int variables = transcription_ == "single_shooting" ? inputs
                  : transcription_ == "multiple_shooting"
                      ? inputs + (ocp.horizon() + 1) * ocp.nx()
                      : inputs * 2 + (2 * ocp.horizon() + 1) * ocp.nx();
  // Soft constraints add a slack per soft side; counted only when the dense size is in reach.
  if (ocp.has_soft_constraints() && variables <= options_.max_variables) {
    variables += transcription::make_transcription(transcription_, ocp)->slack_count();
  }
  if (variables > options_.max_variables) {
    return {false, "SLSQP is dense and this " + transcription_ + " NLP has " + std::to_string(variables) +
                       " variables (max_variables = " + std::to_string(options_.max_variables) +
                       "); use ipopt or altro, or a shorter horizon"};
  }
  return {};
}

OcpResult SlsqpOcpSolver::do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) {
  const auto nlp = transcription::make_transcription(transcription_, ocp);
  nlp->set_guess(guess);
  OcpResult result;
  result.transcription = transcription_;
  const bool warm_fits = warm != nullptr && warm->transcription == transcription_ &&
                         static_cast<int>(warm->nlp.z.size()) == nlp->num_variables();
  result.summary = nlopt::solve_with_slsqp(*nlp, options_, result.nlp, warm_fits ? &warm->nlp : nullptr);
  if (progress_) {
    for (const IterationRecord& r : result.summary.iteration_log) progress_(r);
  }
  if (!result.nlp.z.empty()) {
    result.trajectory = nlp->trajectory(result.nlp.z);
    result.summary.max_slack = nlp->max_slack(result.nlp.z);
  }
  return result;
}

}  // namespace ocplab::backends
