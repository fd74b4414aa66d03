#include "backends/rti/rti_ocp_solver.hpp"

#include <algorithm>
#include <limits>

#include "core/validation.hpp"

namespace ocplab::backends {

RtiOcpSolver::RtiOcpSolver(const SolverConfig& config) : progress_(config.progress) {
  rti::rti_option_table().set_all(options_, config.options, config.option_prefix);
  core::require_valid(config.option_prefix, options_);
}

Support RtiOcpSolver::supports(const core::Ocp& ocp) const {
  if (const Support free = OcpSolver::supports(ocp); !free.ok) return free;
  const std::string why = rti::RtiSqp::unsupported(ocp);
  return {why.empty(), why};
}

OcpResult RtiOcpSolver::do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* /*warm*/) {
  rti::RtiSqp solver(ocp, options_);
  solver.initialize(guess);
  const rti::SqpResult r = solver.solve(ocp.initial_state());
  OcpResult out;
  out.summary.status.code = r.status;
  out.summary.status.message = r.message;
  out.summary.iterations = r.iterations;
  // As the other planners report soft constraints: the cost with their exact penalty,
  // c_max over the hard rows, the accepted violation as max_slack.
  const core::Ocp::SoftViolation soft = ocp.soft_violation(solver.states(), solver.inputs());
  out.summary.cost = solver.cost() + soft.penalty;
  out.summary.c_max = std::max(ocp.hard_constraint_violation(solver.states(), solver.inputs()), solver.max_defect());
  out.summary.max_slack = soft.max;
  out.summary.kkt = r.log.empty() ? std::numeric_limits<double>::quiet_NaN() : r.log.back().dual_infeasibility;
  out.summary.hessian_approximation = "gauss-newton";
  out.summary.iteration_log = r.log;
  if (progress_) {
    for (const IterationRecord& rec : r.log) progress_(rec);
  }
  out.trajectory = solver.trajectory();
  return out;
}

}  // namespace ocplab::backends
