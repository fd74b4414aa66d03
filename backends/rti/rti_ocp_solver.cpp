#include "backends/rti/rti_ocp_solver.hpp"

#include <algorithm>
#include <limits>

#include "core/validation.hpp"

namespace ocplab::backends {

RtiOcpSolver::RtiOcpSolver(const SolverConfig& config) : progress_(config.progress) {
  for (const auto& [key, value] : config.options) {
    const std::string field = config.option_prefix + "." + key;
    if (key == "qp_solver") {
      options_.qp_solver = value;
    } else if (key == "max_iter") {
      options_.sqp_max_iterations = parse_int_option(field, value);
    } else if (key == "tol") {
      options_.sqp_tolerance = parse_double_option(field, value);
    } else if (key == "levenberg") {
      options_.levenberg = parse_double_option(field, value);
    } else if (key == "substeps") {
      options_.rk4.substeps = parse_int_option(field, value);
    } else if (key == "qp_tol") {
      options_.qp.tolerance = parse_double_option(field, value);
    } else if (key == "qp_max_iter") {
      options_.qp.max_iterations = parse_int_option(field, value);
    } else {
      throw core::ValidationError(field, "unknown option of backend rti (known: qp_solver, max_iter, tol, levenberg, "
                                         "substeps, qp_tol, qp_max_iter)");
    }
  }
  std::string error;
  if (!options_.is_valid(&error)) throw core::ValidationError(config.option_prefix, error);
}

Support RtiOcpSolver::supports(const core::Ocp& ocp) const {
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
  out.summary.cost = solver.cost();
  out.summary.c_max = std::max(ocp.constraint_violation(solver.states(), solver.inputs()), solver.max_defect());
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
