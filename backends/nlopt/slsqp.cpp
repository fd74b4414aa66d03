#include "backends/nlopt/slsqp.hpp"

#include <nlopt.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "core/validation.hpp"

namespace ocplab::backends::nlopt {

const core::OptionTable<SlsqpOptions>& slsqp_option_table() {
  using T = core::OptionTable<SlsqpOptions>;
  using R = core::RealRange;
  static const T table(
      "backend nlopt-slsqp",
      {T::integer("max_iter", &SlsqpOptions::max_iter, 1, 1000000000, "major iterations (gradient evaluations)"),
       T::real("ftol_rel", &SlsqpOptions::ftol_rel, R::nonnegative(), "stop: relative change of the objective"),
       T::real("xtol_rel", &SlsqpOptions::xtol_rel, R::nonnegative(), "stop: relative change of the variables"),
       T::real("constraint_tol", &SlsqpOptions::constraint_tol, R::positive(), "NLopt's per-constraint tolerance"),
       T::real("constr_viol_tol", &SlsqpOptions::constr_viol_tol, R::positive(),
               "success needs the final c_max below this"),
       T::real("max_wall_time_s", &SlsqpOptions::max_wall_time_s, R::nonnegative(), "wall-clock limit [s] (0 = none)"),
       T::integer("max_variables", &SlsqpOptions::max_variables, 1, 1000000000,
                  "larger NLPs are refused (dense: memory n^2, time n^3 per iteration)")});
  return table;
}

bool SlsqpOptions::is_valid(std::string* error) const { return slsqp_option_table().is_valid(*this, error); }

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// The NLP seen by NLopt: dense constraint rows, one cache for g and J at the last point.
struct Context {
  core::Nlp* nlp = nullptr;
  nlopt_opt opt = nullptr;
  int n = 0, m = 0;
  std::vector<double> g_l, g_u;
  std::vector<int> equality, upper, lower;  // rows: g = g_l (= g_u); g <= g_u; g >= g_l
  std::vector<double> z_cached, g, jac_values;
  std::vector<double> jac;                   // m x n row-major
  bool g_valid = false, jac_valid = false;
  bool failed = false;
  bool out_of_iterations = false;
  int max_iter = 0;
  NlpSummary* summary = nullptr;
  Clock::time_point start;

  void stop_with_failure() {
    failed = true;
    nlopt_force_stop(opt);
  }

  bool same_point(const double* z) const {
    return z_cached.size() == static_cast<std::size_t>(n) &&
           std::memcmp(z_cached.data(), z, sizeof(double) * static_cast<std::size_t>(n)) == 0;
  }

  /// g (and J) at z; false when the NLP could not evaluate there.
  bool evaluate(const double* z, bool with_jacobian) {
    if (!same_point(z)) {
      z_cached.assign(z, z + n);
      g_valid = jac_valid = false;
    }
    const std::span<const double> zs(z, static_cast<std::size_t>(n));
    if (!g_valid) {
      const auto t0 = Clock::now();
      ++summary->function_evaluations;
      g_valid = nlp->constraints(zs, g);
      summary->function_time_s += seconds_since(t0);
      if (!g_valid) return false;
    }
    if (with_jacobian && !jac_valid) {
      const auto t0 = Clock::now();
      ++summary->derivative_evaluations;
      if (!nlp->jacobian(zs, jac_values)) return false;
      summary->derivative_time_s += seconds_since(t0);
      std::fill(jac.begin(), jac.end(), 0.0);
      const core::SparsityPattern& s = nlp->jacobian_structure();
      for (int e = 0; e < s.nnz(); ++e) {
        jac[static_cast<std::size_t>(s.rows[static_cast<std::size_t>(e)]) * static_cast<std::size_t>(n) +
            static_cast<std::size_t>(s.cols[static_cast<std::size_t>(e)])] += jac_values[static_cast<std::size_t>(e)];
      }
      jac_valid = true;
    }
    return true;
  }

  [[nodiscard]] double violation() const {
    double worst = 0.0;
    for (int i = 0; i < m; ++i) {
      const auto j = static_cast<std::size_t>(i);
      worst = std::max({worst, g_l[j] - g[j], g[j] - g_u[j]});
    }
    return worst;
  }
};

double objective(unsigned n, const double* z, double* grad, void* data) {
  auto& c = *static_cast<Context*>(data);
  const std::span<const double> zs(z, n);
  double f = 0.0;
  const auto t0 = Clock::now();
  ++c.summary->function_evaluations;
  const bool ok = c.nlp->objective(zs, f);
  c.summary->function_time_s += seconds_since(t0);
  if (!ok || !std::isfinite(f)) {
    c.stop_with_failure();
    return std::numeric_limits<double>::max();
  }
  if (grad != nullptr) {
    // SLSQP asks for the gradient once per major iteration: that is the iteration count.
    const auto t1 = Clock::now();
    ++c.summary->derivative_evaluations;
    const bool grad_ok = c.nlp->gradient(zs, std::span<double>(grad, n));
    c.summary->derivative_time_s += seconds_since(t1);
    if (!grad_ok || !c.evaluate(z, false)) {
      c.stop_with_failure();
      return f;
    }
    IterationRecord r;
    r.iteration = c.summary->iterations;
    r.objective = f;
    r.primal_infeasibility = c.violation();
    r.dual_infeasibility = std::numeric_limits<double>::quiet_NaN();
    r.time_s = seconds_since(c.start);
    c.summary->iteration_log.push_back(r);
    if (c.summary->iterations >= c.max_iter) {
      c.out_of_iterations = true;
      nlopt_force_stop(c.opt);
    }
    ++c.summary->iterations;
  }
  return f;
}

/// The constraint rows of one kind, as c(z) <= 0 (or = 0) with NLopt's m x n gradient.
template <int Kind>  // 0: equality g - g_l; 1: g - g_u; 2: g_l - g
void rows(unsigned m, double* result, unsigned n, const double* z, double* grad, void* data) {
  auto& c = *static_cast<Context*>(data);
  const std::vector<int>& idx = Kind == 0 ? c.equality : (Kind == 1 ? c.upper : c.lower);
  if (!c.evaluate(z, grad != nullptr)) {
    c.stop_with_failure();
    std::fill(result, result + m, 0.0);
    if (grad != nullptr) std::fill(grad, grad + static_cast<std::size_t>(m) * n, 0.0);
    return;
  }
  for (unsigned i = 0; i < m; ++i) {
    const auto row = static_cast<std::size_t>(idx[i]);
    result[i] = Kind == 0 ? c.g[row] - c.g_l[row] : (Kind == 1 ? c.g[row] - c.g_u[row] : c.g_l[row] - c.g[row]);
    if (grad != nullptr) {
      const double sign = Kind == 2 ? -1.0 : 1.0;
      for (unsigned j = 0; j < n; ++j) grad[static_cast<std::size_t>(i) * n + j] = sign * c.jac[row * n + j];
    }
  }
}

core::Status map_status(nlopt_result code, const Context& c, double c_max, double tol) {
  core::Status s;
  s.native_code = static_cast<int>(code);
  const bool feasible = std::isfinite(c_max) && c_max <= tol;
  if (c.failed) {
    s.code = core::StatusCode::nan_detected;
    s.nan_origin = core::NanOrigin::model;
    s.message = "the NLP could not be evaluated at an iterate (a non-finite value)";
  } else if (c.out_of_iterations || code == NLOPT_MAXEVAL_REACHED) {
    s.code = core::StatusCode::max_iterations;
    s.message = "iteration limit reached";
  } else if (code == NLOPT_MAXTIME_REACHED) {
    s.code = core::StatusCode::timeout;
    s.message = "wall-time limit reached";
  } else if (code == NLOPT_SUCCESS || code == NLOPT_STOPVAL_REACHED || code == NLOPT_FTOL_REACHED ||
             code == NLOPT_XTOL_REACHED) {
    s.code = feasible ? core::StatusCode::success : core::StatusCode::locally_infeasible;
    s.message = feasible ? "converged" : "converged to a point that violates the constraints by " +
                                             core::format_number(c_max);
  } else if (code == NLOPT_ROUNDOFF_LIMITED) {
    s.code = feasible ? core::StatusCode::acceptable : core::StatusCode::no_progress;
    s.message = "roundoff limited the progress";
  } else if (code == NLOPT_INVALID_ARGS) {
    s.code = core::StatusCode::invalid_input;
    s.message = "NLopt rejected the problem (invalid arguments)";
  } else if (code == NLOPT_OUT_OF_MEMORY) {
    s.code = core::StatusCode::internal_error;
    s.message = "NLopt ran out of memory";
  } else {
    // NLOPT_FAILURE: SLSQP's line search or its LSQ subproblem failed (singular, iteration limit).
    s.code = feasible ? core::StatusCode::acceptable : core::StatusCode::no_progress;
    s.message = "SLSQP stopped: its line search or least-squares subproblem failed";
  }
  return s;
}

}  // namespace

NlpSummary solve_with_slsqp(core::Nlp& nlp, const SlsqpOptions& options, NlpSolution& solution,
                            const NlpSolution* warm) {
  NlpSummary summary;
  summary.backend = "nlopt-slsqp";
  summary.hessian_approximation = "bfgs (dense, SLSQP)";
  const auto start = Clock::now();
  solution = {};
  std::string error;
  if (!options.is_valid(&error)) {
    summary.status = {core::StatusCode::invalid_input, core::NanOrigin::none, 0, error};
    return summary;
  }
  const int n = nlp.num_variables(), m = nlp.num_constraints();
  if (n > options.max_variables) {
    summary.status = {core::StatusCode::invalid_input, core::NanOrigin::none, 0,
                      "SLSQP is dense: " + std::to_string(n) + " variables exceed max_variables = " +
                          std::to_string(options.max_variables)};
    return summary;
  }
  Context c;
  c.nlp = &nlp;
  c.n = n;
  c.m = m;
  c.summary = &summary;
  c.start = start;
  c.max_iter = options.max_iter;
  std::vector<double> z_l(static_cast<std::size_t>(n)), z_u(static_cast<std::size_t>(n));
  c.g_l.resize(static_cast<std::size_t>(m));
  c.g_u.resize(static_cast<std::size_t>(m));
  nlp.bounds(z_l, z_u, c.g_l, c.g_u);
  for (int i = 0; i < m; ++i) {
    const auto j = static_cast<std::size_t>(i);
    if (c.g_l[j] == c.g_u[j]) {
      c.equality.push_back(i);
    } else {
      if (std::isfinite(c.g_u[j])) c.upper.push_back(i);
      if (std::isfinite(c.g_l[j])) c.lower.push_back(i);
    }
  }
  c.g.resize(static_cast<std::size_t>(m));
  c.jac.resize(static_cast<std::size_t>(m) * static_cast<std::size_t>(n));
  c.jac_values.resize(static_cast<std::size_t>(nlp.jacobian_structure().nnz()));

  std::vector<double> z(static_cast<std::size_t>(n));
  if (warm != nullptr && warm->z.size() == z.size()) {
    z = warm->z;
  } else {
    nlp.initial_guess(z);
  }
  for (std::size_t i = 0; i < z.size(); ++i) z[i] = std::clamp(z[i], z_l[i], z_u[i]);

  nlopt_opt opt = nlopt_create(NLOPT_LD_SLSQP, static_cast<unsigned>(n));
  c.opt = opt;
  nlopt_set_lower_bounds(opt, z_l.data());
  nlopt_set_upper_bounds(opt, z_u.data());
  nlopt_set_min_objective(opt, objective, &c);
  auto add = [&](const std::vector<int>& idx, nlopt_mfunc f, bool equality) {
    if (idx.empty()) return;
    const std::vector<double> tol(idx.size(), options.constraint_tol);
    if (equality) {
      nlopt_add_equality_mconstraint(opt, static_cast<unsigned>(idx.size()), f, &c, tol.data());
    } else {
      nlopt_add_inequality_mconstraint(opt, static_cast<unsigned>(idx.size()), f, &c, tol.data());
    }
  };
  add(c.equality, rows<0>, true);
  add(c.upper, rows<1>, false);
  add(c.lower, rows<2>, false);
  // The evaluation budget backs up the iteration limit (line-search evaluations included).
  nlopt_set_maxeval(opt, 50 * options.max_iter + 100);
  nlopt_set_ftol_rel(opt, options.ftol_rel);
  nlopt_set_xtol_rel(opt, options.xtol_rel);
  if (options.max_wall_time_s > 0.0) nlopt_set_maxtime(opt, options.max_wall_time_s);
  double f = 0.0;
  const nlopt_result code = nlopt_optimize(opt, z.data(), &f);
  nlopt_destroy(opt);

  solution.z = z;
  // Our own measures at the returned point.
  double cost = 0.0;
  std::vector<double> g(static_cast<std::size_t>(m));
  const bool evaluated = nlp.objective(z, cost) && nlp.constraints(z, g);
  summary.cost = evaluated ? cost : std::numeric_limits<double>::quiet_NaN();
  summary.c_max = evaluated ? max_constraint_violation(nlp, z, g) : std::numeric_limits<double>::quiet_NaN();
  summary.status = map_status(code, c, summary.c_max, options.constr_viol_tol);
  if (!evaluated && summary.status.code != core::StatusCode::nan_detected) {
    summary.status = {core::StatusCode::nan_detected, core::NanOrigin::model, static_cast<int>(code),
                      "the NLP could not be evaluated at the returned point"};
  }
  summary.solve_time_s = seconds_since(start);
  return summary;
}

}  // namespace ocplab::backends::nlopt
