#include "backends/nlp_summary.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

namespace ocplab::backends {

namespace {

// "%.6g"-style formatting that keeps NaN readable.
std::string num(double v) {
  if (std::isnan(v)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.6g", v);
  return buffer;
}

std::string sci(double v) {
  if (std::isnan(v)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.3e", v);
  return buffer;
}

// Violation of lo <= v <= hi, with infinite bounds ignored; NaN if v is not finite.
double violation(double v, double lo, double hi) {
  if (!std::isfinite(v)) return std::numeric_limits<double>::quiet_NaN();
  double worst = 0.0;
  if (std::isfinite(lo)) worst = std::max(worst, lo - v);
  if (std::isfinite(hi)) worst = std::max(worst, v - hi);
  return worst;
}

}  // namespace

double max_constraint_violation(std::span<const double> z, std::span<const double> z_l,
                                std::span<const double> z_u, std::span<const double> g,
                                std::span<const double> g_l, std::span<const double> g_u) {
  if (z_l.size() != z.size() || z_u.size() != z.size() || g_l.size() != g.size() ||
      g_u.size() != g.size()) {
    throw std::invalid_argument("max_constraint_violation: bound sizes do not match z and g");
  }
  double worst = 0.0;
  for (std::size_t i = 0; i < z.size(); ++i) {
    const double v = violation(z[i], z_l[i], z_u[i]);
    if (std::isnan(v)) return v;
    worst = std::max(worst, v);
  }
  for (std::size_t j = 0; j < g.size(); ++j) {
    const double v = violation(g[j], g_l[j], g_u[j]);
    if (std::isnan(v)) return v;
    worst = std::max(worst, v);
  }
  return worst;
}

double max_constraint_violation(const core::Nlp& nlp, std::span<const double> z,
                                std::span<const double> g) {
  const auto n = static_cast<std::size_t>(nlp.num_variables());
  const auto m = static_cast<std::size_t>(nlp.num_constraints());
  if (z.size() != n || g.size() != m) {
    throw std::invalid_argument("max_constraint_violation: z or g does not match the NLP's sizes");
  }
  std::vector<double> z_l(n), z_u(n), g_l(m), g_u(m);
  nlp.bounds(z_l, z_u, g_l, g_u);
  return max_constraint_violation(z, z_l, z_u, g, g_l, g_u);
}

std::string NlpSummary::brief_report() const {
  std::string s = backend;
  s += ": ";
  s += core::to_string(status.code);
  s += ", ";
  s += std::to_string(iterations);
  s += iterations == 1 ? " iteration" : " iterations";
  s += ", cost " + num(cost);
  s += ", c_max " + sci(c_max);
  if (max_slack > 0.0) s += ", max_slack " + sci(max_slack);
  s += ", kkt " + sci(kkt);
  s += ", " + num(solve_time_s) + " s";
  return s;
}

std::string NlpSummary::full_report() const {
  std::string s;
  s += "Solver:              " + backend + "\n";
  s += "Status:              " + core::describe(status) + "\n";
  s += "Iterations:          " + std::to_string(iterations) + "\n";
  s += "Final cost:          " + num(cost) + "\n";
  s += "Constraint viol.:    " + sci(c_max) + "  (c_max at the returned point)\n";
  if (max_slack > 0.0) s += "Soft violation:      " + sci(max_slack) + "  (largest slack of a soft constraint)\n";
  s += "KKT residual:        " + sci(kkt) + "  (dual infeasibility " + sci(dual_infeasibility) +
       ", complementarity " + sci(complementarity) + ")\n";
  if (!hessian_approximation.empty()) s += "Hessian:             " + hessian_approximation + "\n";
  if (derivative_test_errors >= 0) {
    s += "Derivative test:     " + std::to_string(derivative_test_errors) + " error(s)\n";
  }
  s += "Time (s):            total " + num(solve_time_s) + ", functions " + num(function_time_s) +
       ", derivatives " + num(derivative_time_s) + "\n";
  s += "Evaluations:         " + std::to_string(function_evaluations) + " function, " +
       std::to_string(derivative_evaluations) + " derivative\n";
  if (!iteration_log.empty()) {
    s += "  iter        objective      inf_pr      inf_du        mu  ls    time_s\n";
    for (const IterationRecord& r : iteration_log) {
      char line[160];
      std::snprintf(line, sizeof line, "  %4d%c %16.8e  %10.3e  %10.3e  %8.1e  %2d  %8.4f\n",
                    r.iteration, r.restoration ? 'r' : ' ', r.objective, r.primal_infeasibility,
                    r.dual_infeasibility, r.mu, r.line_search_trials, r.time_s);
      s += line;
    }
  }
  return s;
}

}  // namespace ocplab::backends
