#include "backends/ipopt/ipopt_ocp_solver.hpp"

#include <algorithm>

#include "backends/transcription/transcription.hpp"
#include "core/transcription_kind.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {

IpoptOcpSolver::IpoptOcpSolver(const SolverConfig& config)
    : transcription_(config.transcription.empty()
                         ? "multiple_shooting"
                         : core::transcription_table().canonical("transcription", config.transcription)) {
  IpoptOcpOptions o;
  const core::OptionTable<IpoptOcpOptions>& table = ipopt_option_table();
  for (const auto& [key, text] : config.options) {
    const std::string field = config.option_prefix + "." + key;
    if (table.find(key) != nullptr) {
      table.set(o, key, text, config.option_prefix);
    } else if (text.find_first_not_of("+-0123456789") == std::string::npos && !text.empty()) {
      o.ipopt.extra.emplace_back(key, core::parse_integer(field, text));
    } else if (text.find_first_of(".eE") != std::string::npos &&
               text.find_first_not_of("+-0123456789.eE") == std::string::npos) {
      o.ipopt.extra.emplace_back(key, core::parse_real(field, text));
    } else {
      o.ipopt.extra.emplace_back(key, text);
    }
  }
  // gauss-newton is ours: Ipopt gets it as a user Hessian ("exact" to Ipopt); auto
  // starts limited-memory and switches to exact (do_solve).
  auto_ = o.hessian == "auto";
  auto_switch_tol_ = o.auto_switch_tol;
  hessian_mode_ = o.hessian == "gauss-newton" ? transcription::HessianMode::gauss_newton
                                              : transcription::HessianMode::exact;
  o.ipopt.hessian_approximation = o.hessian == "limited-memory" ? "limited-memory" : "exact";
  options_ = std::move(o.ipopt);
  // A pass-through option Ipopt rejects is named by its key, as the typed ones are
  // (IpoptOptions::is_valid calls the k-th one "extra[k]").
  std::string error;
  if (!options_.is_valid(&error) && error.rfind("extra[", 0) == 0) {
    const std::size_t k = std::stoul(error.substr(6));
    const auto colon = error.find(": ");
    if (k < options_.extra.size() && colon != std::string::npos) {
      throw core::ValidationError(config.option_prefix + "." + options_.extra[k].first, error.substr(colon + 2));
    }
  }
  core::require_valid(config.option_prefix, options_);
  options_.progress = config.progress;
}

const core::OptionTable<IpoptOcpOptions>& ipopt_option_table() {
  using T = core::OptionTable<IpoptOcpOptions>;
  using R = core::RealRange;
  static const T table(
      "backend ipopt",
      {T::real("tol", [](auto& o) -> auto& { return o.ipopt.tol; }, R::positive(), "Ipopt's scaled optimality tolerance"),
       T::real("constr_viol_tol", [](auto& o) -> auto& { return o.ipopt.constr_viol_tol; }, R::positive(),
               "absolute constraint violation for success"),
       T::real("acceptable_tol", [](auto& o) -> auto& { return o.ipopt.acceptable_tol; }, R::positive(),
               "scaled tolerance of an acceptable point"),
       T::real("acceptable_constr_viol_tol", [](auto& o) -> auto& { return o.ipopt.acceptable_constr_viol_tol; },
               R::positive(), "constraint violation allowed at an acceptable point"),
       T::integer("max_iter", [](auto& o) -> auto& { return o.ipopt.max_iter; }, 0, 1000000000, "iteration limit"),
       T::real("max_wall_time_s", [](auto& o) -> auto& { return o.ipopt.max_wall_time_s; }, R::nonnegative(),
               "wall-clock limit [s] (0 = none)"),
       T::text("linear_solver", [](auto& o) -> auto& { return o.ipopt.linear_solver; },
               "linear solver (the Debian Ipopt has mumps only)"),
       T::choice("hessian_approximation", &IpoptOcpOptions::hessian,
                 {"auto", "exact", "gauss-newton", "limited-memory"},
                 "auto: limited-memory to auto_switch_tol, then exact Newton warm-started"),
       T::real("auto_switch_tol", &IpoptOcpOptions::auto_switch_tol, R::positive(),
               "where auto switches from limited-memory to exact"),
       T::flag("warm_start", [](auto& o) -> auto& { return o.ipopt.warm_start; },
               "start from the warm point's multipliers too"),
       T::integer("print_level", [](auto& o) -> auto& { return o.ipopt.print_level; }, 0, 12,
                  "Ipopt's own output to stdout (0 = none)"),
       T::choice("derivative_test", [](auto& o) -> auto& { return o.ipopt.derivative_test; },
                 {"none", "first-order", "second-order", "only-second-order"},
                 "Ipopt's derivative checker at the start")});
  return table;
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
    // One time limit for both phases: the exact phase gets what the first left.
    const double limit = options_.max_wall_time_s;
    const double left = limit - s1.solve_time_s;
    if (!usable || first.z.empty() || (limit > 0.0 && !(left > 0.0))) {
      result.summary = s1;
      if (usable && !first.z.empty()) {
        result.summary.status.code = core::StatusCode::timeout;
        result.summary.status.message = "the limited-memory phase used the whole max_wall_time_s";
      }
      result.nlp = std::move(first);
    } else {
      // Phase 2: exact Newton from there (primal and dual), quadratic near the optimum.
      IpoptOptions refine = options_;
      refine.warm_start = true;
      if (limit > 0.0) refine.max_wall_time_s = left;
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
  if (!result.nlp.z.empty()) {
    result.trajectory = nlp->trajectory(result.nlp.z);
    result.summary.max_slack = nlp->max_slack(result.nlp.z);
  }
  if (hessian_mode_ == transcription::HessianMode::gauss_newton) result.summary.hessian_approximation = "gauss-newton";
  return result;
}

}  // namespace ocplab::backends
