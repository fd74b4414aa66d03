#include "backends/nlopt/derivative_free.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/validation.hpp"

namespace ocplab::backends::nlopt {
namespace {

struct Context {
  const std::function<double(const std::vector<double>&)>* f;
  DerivativeFreeResult* result;
  std::vector<double> x;
};

double trampoline(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // derivative-free algorithms never ask
  auto* c = static_cast<Context*>(data);
  c->x.assign(x, x + n);
  double v = (*c->f)(c->x);
  // A failed simulation is a very bad point, not a reason to stop.
  if (!std::isfinite(v)) v = std::numeric_limits<double>::max() / 4;
  c->result->history.push_back({c->x, v});
  if (c->result->history.size() == 1 || v < c->result->f) {
    c->result->f = v;
    c->result->x = c->x;
  }
  return v;
}

}  // namespace

void DerivativeFreeOptions::validate() const {
  if (algorithm != "bobyqa" && algorithm != "cobyla") {
    throw core::ValidationError("algorithm", "must be bobyqa or cobyla (got '" + algorithm + "')");
  }
  if (max_evaluations < 2) throw core::ValidationError("max_evaluations", "must be >= 2");
  if (!(x_tolerance >= 0.0) || !(f_tolerance >= 0.0)) throw core::ValidationError("tolerance", "must be >= 0");
  if (!(initial_step > 0.0)) throw core::ValidationError("initial_step", "must be > 0");
}

DerivativeFreeResult minimize(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                              const std::vector<double>& lower, const std::vector<double>& upper,
                              const DerivativeFreeOptions& options) {
  options.validate();
  const std::size_t n = x0.size();
  if (n == 0) throw core::ValidationError("x0", "no parameters");
  if (lower.size() != n || upper.size() != n) throw core::ValidationError("bounds", "sizes differ from x0");
  for (std::size_t i = 0; i < n; ++i) {
    if (!(lower[i] < upper[i])) throw core::ValidationError("bounds", "lower must be below upper for every parameter");
    x0[i] = std::clamp(x0[i], lower[i], upper[i]);
  }
  DerivativeFreeResult result;
  Context ctx{&f, &result, {}};
  // BOBYQA needs at least two parameters (its quadratic model); one parameter goes to COBYLA.
  const nlopt_algorithm alg = options.algorithm == "bobyqa" && n >= 2 ? NLOPT_LN_BOBYQA : NLOPT_LN_COBYLA;
  nlopt_opt opt = nlopt_create(alg, static_cast<unsigned>(n));
  nlopt_set_lower_bounds(opt, lower.data());
  nlopt_set_upper_bounds(opt, upper.data());
  nlopt_set_min_objective(opt, trampoline, &ctx);
  nlopt_set_maxeval(opt, options.max_evaluations);
  nlopt_set_xtol_rel(opt, options.x_tolerance);
  nlopt_set_ftol_rel(opt, options.f_tolerance);
  std::vector<double> step(n);
  for (std::size_t i = 0; i < n; ++i) step[i] = std::min(options.initial_step, 0.5 * (upper[i] - lower[i]));
  nlopt_set_initial_step(opt, step.data());
  double fmin = 0.0;
  std::vector<double> x = x0;
  const nlopt_result code = nlopt_optimize(opt, x.data(), &fmin);
  nlopt_destroy(opt);
  result.status.native_code = static_cast<int>(code);
  if (code == NLOPT_MAXEVAL_REACHED) {
    result.status.code = core::StatusCode::max_iterations;
    result.status.message = "evaluation budget used";
  } else if (code > 0) {
    result.status.message = "tolerance reached";
  } else {
    result.status.code = core::StatusCode::internal_error;
    result.status.message = "NLopt failed (code " + std::to_string(static_cast<int>(code)) + ")";
  }
  return result;
}

}  // namespace ocplab::backends::nlopt
