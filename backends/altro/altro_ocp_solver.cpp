#include "backends/altro/altro_ocp_solver.hpp"

#include "core/validation.hpp"

namespace ocplab::backends {

AltroOcpSolver::AltroOcpSolver(const SolverConfig& config) {
  altro::altro_option_table().set_all(options_, config.options, config.option_prefix);
  options_.progress = config.progress;
  core::require_valid(config.option_prefix, options_);
}

Support AltroOcpSolver::supports(const core::Ocp& ocp) const {
  // A free initial state component (horizon.free_time) is a variable of the backward
  // pass (AltroSolver), so OcpSolver's refusal of it does not apply.
  const std::string why = altro::AltroSolver::unsupported(ocp);
  return {why.empty(), why};
}

OcpResult AltroOcpSolver::do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) {
  altro::AltroSolver solver(ocp, options_);
  const bool warm_fits = warm != nullptr && warm->summary.backend == "altro" &&
                         static_cast<int>(warm->nlp.lambda.size()) == solver.multiplier_count() + 1 &&
                         warm->trajectory.x.cols() == ocp.horizon() + 1 && warm->trajectory.u.rows() == ocp.nu();
  if (warm_fits) {
    const std::span<const double> lambda(warm->nlp.lambda);
    solver.initialize_warm(warm->trajectory, lambda.first(lambda.size() - 1), lambda.back());
  } else {
    solver.initialize(guess);
  }
  const altro::AltroResult r = solver.solve();
  OcpResult out;
  out.summary.status.code = r.status;
  out.summary.status.message = r.message + " (" + std::to_string(r.outer_iterations) + " AL iterations, " +
                               std::to_string(r.infeasible_iterations) + " with slacks; " +
                               std::to_string(r.projection_iterations) + " projection steps)";
  out.summary.iterations = r.ilqr_iterations;
  out.summary.outer_iterations = r.outer_iterations;
  out.summary.projection_iterations = r.projection_iterations;
  out.summary.cost = r.cost;
  out.summary.c_max = r.c_max;
  out.summary.max_slack = r.max_slack;
  out.summary.kkt = r.gradient;
  out.summary.hessian_approximation = "gauss-newton";
  out.summary.iteration_log = r.log;
  out.trajectory = solver.trajectory();
  out.nlp.lambda = solver.multipliers();
  out.nlp.lambda.push_back(r.penalty);
  return out;
}

}  // namespace ocplab::backends
