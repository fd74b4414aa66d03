#include "backends/ipopt/ipopt_ocp_solver.hpp"

#include <algorithm>

#include "backends/transcription/transcription.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {

IpoptOcpSolver::IpoptOcpSolver(const SolverConfig& config)
    : transcription_(config.transcription.empty() ? "multiple_shooting" : config.transcription) {
  // Resolve aliases and reject unknown transcriptions up front.
  if (transcription_ == "ms") transcription_ = "multiple_shooting";
  if (transcription_ == "hermite_simpson") transcription_ = "collocation";
  if (transcription_ == "ss") transcription_ = "single_shooting";
  if (transcription_ != "multiple_shooting" && transcription_ != "collocation" && transcription_ != "single_shooting") {
    throw core::ValidationError("transcription", "unknown transcription '" + config.transcription +
                                                     "' (expected multiple_shooting, collocation or single_shooting)");
  }
  for (const auto& [key, text] : config.options) {
    const std::string field = config.option_prefix + "." + key;
    if (key == "tol") {
      options_.tol = parse_double_option(field, text);
    } else if (key == "constr_viol_tol") {
      options_.constr_viol_tol = parse_double_option(field, text);
    } else if (key == "acceptable_tol") {
      options_.acceptable_tol = parse_double_option(field, text);
    } else if (key == "acceptable_constr_viol_tol") {
      options_.acceptable_constr_viol_tol = parse_double_option(field, text);
    } else if (key == "max_iter") {
      options_.max_iter = parse_int_option(field, text);
    } else if (key == "max_wall_time_s") {
      options_.max_wall_time_s = parse_double_option(field, text);
    } else if (key == "linear_solver") {
      options_.linear_solver = text;
    } else if (key == "hessian_approximation") {
      // gauss-newton is ours: Ipopt gets it as a user Hessian ("exact" to Ipopt).
      auto_ = text == "auto";
      if (text == "gauss-newton") {
        hessian_mode_ = transcription::HessianMode::gauss_newton;
        options_.hessian_approximation = "exact";
      } else if (auto_) {
        hessian_mode_ = transcription::HessianMode::exact;
        options_.hessian_approximation = "exact";
      } else {
        hessian_mode_ = transcription::HessianMode::exact;
        options_.hessian_approximation = text;
      }
    } else if (key == "auto_switch_tol") {
      auto_switch_tol_ = parse_double_option(field, text);
      if (!(auto_switch_tol_ > 0.0)) throw core::ValidationError(field, "must be positive (got " + text + ")");
    } else if (key == "warm_start") {
      options_.warm_start = parse_bool_option(field, text);
    } else if (key == "print_level") {
      options_.print_level = parse_int_option(field, text);
    } else if (key == "derivative_test") {
      options_.derivative_test = text;
    } else if (text.find_first_not_of("+-0123456789") == std::string::npos && !text.empty()) {
      options_.extra.emplace_back(key, parse_int_option(field, text));
    } else if (text.find_first_of(".eE") != std::string::npos &&
               text.find_first_not_of("+-0123456789.eE") == std::string::npos) {
      options_.extra.emplace_back(key, parse_double_option(field, text));
    } else {
      options_.extra.emplace_back(key, text);
    }
  }
  core::require_valid(config.option_prefix, options_);
  options_.progress = config.progress;
}

OcpResult IpoptOcpSolver::do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) {
  const auto nlp = transcription::make_transcription(transcription_, ocp);
  nlp->set_hessian_mode(hessian_mode_);
  nlp->set_guess(guess);
  OcpResult result;
  result.transcription = transcription_;
  const bool warm_fits = warm != nullptr && warm->transcription == transcription_ &&
                         static_cast<int>(warm->nlp.z.size()) == nlp->num_variables();
  const NlpSolution* start = warm_fits ? &warm->nlp : nullptr;
  if (auto_ && nlp->has_hessian()) {
    // Phase 1: quasi-Newton, robust far from the optimum, to a loose tolerance.
    IpoptOptions loose = options_;
    loose.hessian_approximation = "limited-memory";
    loose.tol = std::max(options_.tol, auto_switch_tol_);
    loose.acceptable_tol = std::max(options_.acceptable_tol, auto_switch_tol_);
    NlpSolution first;
    const NlpSummary s1 = solve_with_ipopt(*nlp, loose, first, start);
    const bool usable = s1.status.ok() || s1.status.code == core::StatusCode::max_iterations;
    if (!usable || first.z.empty()) {
      result.summary = s1;
      result.nlp = std::move(first);
    } else {
      // Phase 2: exact Newton from there (primal and dual), quadratic near the optimum.
      IpoptOptions refine = options_;
      refine.warm_start = true;
      if (options_.progress) {  // number the exact phase's iterations after the first phase's
        refine.progress = [&, offset = s1.iterations, t0 = s1.solve_time_s](IterationRecord r) {
          r.iteration += offset;
          r.time_s += t0;
          options_.progress(r);
        };
      }
      result.summary = solve_with_ipopt(*nlp, refine, result.nlp, &first);
      result.summary.iterations += s1.iterations;
      result.summary.function_evaluations += s1.function_evaluations;
      result.summary.derivative_evaluations += s1.derivative_evaluations;
      result.summary.function_time_s += s1.function_time_s;
      result.summary.derivative_time_s += s1.derivative_time_s;
      std::vector<IterationRecord> log = s1.iteration_log;
      for (IterationRecord r : result.summary.iteration_log) {
        r.iteration += s1.iterations;
        r.time_s += s1.solve_time_s;
        log.push_back(r);
      }
      result.summary.iteration_log = std::move(log);
      result.summary.status.message = "limited-memory phase: " + std::to_string(s1.iterations) +
                                      " iterations to " + core::format_number(loose.tol) + "; exact phase: " +
                                      result.summary.status.message;
    }
    result.summary.hessian_approximation = "auto (limited-memory, then exact)";
  } else {
    result.summary = solve_with_ipopt(*nlp, options_, result.nlp, start);
  }
  if (!result.nlp.z.empty()) result.trajectory = nlp->trajectory(result.nlp.z);
  if (hessian_mode_ == transcription::HessianMode::gauss_newton) result.summary.hessian_approximation = "gauss-newton";
  return result;
}

}  // namespace ocplab::backends
