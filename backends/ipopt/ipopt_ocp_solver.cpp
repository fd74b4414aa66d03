#include "backends/ipopt/ipopt_ocp_solver.hpp"

#include "backends/transcription/transcription.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {

IpoptOcpSolver::IpoptOcpSolver(const SolverConfig& config) : transcription_(config.transcription) {
  // Resolve aliases and reject unknown transcriptions up front.
  if (transcription_ == "ms") transcription_ = "multiple_shooting";
  if (transcription_ == "hermite_simpson") transcription_ = "collocation";
  if (transcription_ != "multiple_shooting" && transcription_ != "collocation") {
    throw core::ValidationError("transcription", "unknown transcription '" + config.transcription +
                                                     "' (expected multiple_shooting or collocation)");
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
      if (text == "gauss-newton") {
        hessian_mode_ = transcription::HessianMode::gauss_newton;
        options_.hessian_approximation = "exact";
      } else {
        hessian_mode_ = transcription::HessianMode::exact;
        options_.hessian_approximation = text;
      }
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
}

OcpResult IpoptOcpSolver::do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) {
  const auto nlp = transcription::make_transcription(transcription_, ocp);
  nlp->set_hessian_mode(hessian_mode_);
  nlp->set_guess(guess);
  OcpResult result;
  result.transcription = transcription_;
  const bool warm_fits = warm != nullptr && warm->transcription == transcription_ &&
                         static_cast<int>(warm->nlp.z.size()) == nlp->num_variables();
  result.summary = solve_with_ipopt(*nlp, options_, result.nlp, warm_fits ? &warm->nlp : nullptr);
  if (!result.nlp.z.empty()) result.trajectory = nlp->trajectory(result.nlp.z);
  if (hessian_mode_ == transcription::HessianMode::gauss_newton) result.summary.hessian_approximation = "gauss-newton";
  return result;
}

}  // namespace ocplab::backends
