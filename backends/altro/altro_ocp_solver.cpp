#include "backends/altro/altro_ocp_solver.hpp"

#include "core/validation.hpp"

namespace ocplab::backends {

AltroOcpSolver::AltroOcpSolver(const SolverConfig& config) {
  for (const auto& [key, value] : config.options) {
    const std::string field = config.option_prefix + "." + key;
    auto real = [&](double& target) { target = parse_double_option(field, value); };
    auto integer = [&](int& target) { target = parse_int_option(field, value); };
    auto flag = [&](bool& target) { target = parse_bool_option(field, value); };
    if (key == "max_iterations_inner") {
      integer(options_.max_iterations_inner);
    } else if (key == "max_iterations_outer") {
      integer(options_.max_iterations_outer);
    } else if (key == "max_iterations_total") {
      integer(options_.max_iterations_total);
    } else if (key == "constraint_tolerance") {
      real(options_.constraint_tolerance);
    } else if (key == "cost_tolerance") {
      real(options_.cost_tolerance);
    } else if (key == "cost_tolerance_intermediate") {
      real(options_.cost_tolerance_intermediate);
    } else if (key == "gradient_tolerance") {
      real(options_.gradient_tolerance);
    } else if (key == "penalty_initial") {
      real(options_.penalty_initial);
    } else if (key == "penalty_scaling") {
      real(options_.penalty_scaling);
    } else if (key == "penalty_max") {
      real(options_.penalty_max);
    } else if (key == "penalty_per_row") {
      flag(options_.penalty_per_row);
    } else if (key == "projection") {
      flag(options_.projection);
    } else if (key == "projection_switch") {
      real(options_.projection_switch);
    } else if (key == "max_projection_iterations") {
      integer(options_.max_projection_iterations);
    } else if (key == "infeasible_start") {
      using Mode = altro::AltroOptions::InfeasibleStart;
      if (value == "auto") {
        options_.infeasible_start = Mode::automatic;
      } else {
        options_.infeasible_start = parse_bool_option(field, value) ? Mode::yes : Mode::no;
      }
    } else if (key == "slack_weight") {
      real(options_.slack_weight);
    } else if (key == "slack_tolerance") {
      real(options_.slack_tolerance);
    } else if (key == "max_time_s") {
      real(options_.max_time_s);
    } else if (key == "substeps") {
      integer(options_.rk4.substeps);
    } else if (key == "verbose") {
      flag(options_.verbose);
    } else {
      throw core::ValidationError(
          field, "unknown option of backend altro (known: max_iterations_inner, max_iterations_outer, "
                 "max_iterations_total, constraint_tolerance, cost_tolerance, cost_tolerance_intermediate, "
                 "gradient_tolerance, penalty_initial, penalty_scaling, penalty_max, penalty_per_row, projection, "
                 "projection_switch, max_projection_iterations, infeasible_start, slack_weight, slack_tolerance, "
                 "max_time_s, substeps, verbose)");
    }
  }
  options_.progress = config.progress;
  std::string error;
  if (!options_.is_valid(&error)) {
    // "penalty_scaling: must be > 1" -> planner.options.penalty_scaling
    const std::size_t colon = error.find(':');
    const std::string key = colon == std::string::npos ? "" : error.substr(0, colon);
    throw core::ValidationError(key.empty() || key.find('/') != std::string::npos ? config.option_prefix
                                                                                   : config.option_prefix + "." + key,
                                colon == std::string::npos ? error : error.substr(colon + 2));
  }
}

Support AltroOcpSolver::supports(const core::Ocp& ocp) const {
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
  out.summary.kkt = r.gradient;
  out.summary.hessian_approximation = "gauss-newton";
  out.summary.iteration_log = r.log;
  out.trajectory = solver.trajectory();
  out.nlp.lambda = solver.multipliers();
  out.nlp.lambda.push_back(r.penalty);
  return out;
}

}  // namespace ocplab::backends
