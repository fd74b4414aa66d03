#pragma once
// Bound-constrained derivative-free minimization with NLopt (BOBYQA or COBYLA),
// for objectives that are whole simulations (closed-loop weight tuning): no
// gradients, every evaluation recorded, a non-finite value treated as a very bad
// point rather than an error.
#include <functional>
#include <string>
#include <vector>

#include "core/status.hpp"

namespace ocplab::backends::nlopt {

struct DerivativeFreeOptions {
  std::string algorithm = "bobyqa";  // bobyqa | cobyla
  int max_evaluations = 40;
  double x_tolerance = 1e-3;         // relative, on the parameters
  double f_tolerance = 1e-4;         // relative, on the objective
  double initial_step = 0.5;         // in parameter units (the tuner works in log10 of the weights)
  /// Throws core::ValidationError naming the field.
  void validate() const;
};

struct Evaluation {
  std::vector<double> x;
  double f = 0.0;
};

struct DerivativeFreeResult {
  core::Status status;            // success (a tolerance met) or max_iterations (evaluation budget)
  std::vector<double> x;          // the best point evaluated
  double f = 0.0;
  std::vector<Evaluation> history;  // every evaluation, in order
};

/// Minimizes f over lower <= x <= upper from x0 (clamped into the box).
DerivativeFreeResult minimize(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x0,
                              const std::vector<double>& lower, const std::vector<double>& upper,
                              const DerivativeFreeOptions& options = {});

}  // namespace ocplab::backends::nlopt
