#pragma once
// A sparse nonlinear program, the interface transcriptions produce and
// general-purpose NLP solvers (Ipopt, NLopt) consume:
//
//   minimize f(z)  subject to  z_l <= z <= z_u,  g_l <= g(z) <= g_u.
//
// Infinite bounds are +-infinity (std::numeric_limits<double>::infinity()).
// Sparse matrices are triplets (row, col) with 0-based indices; the Lagrangian
// Hessian lists the lower triangle only (row >= col).  Evaluation functions
// return false when they cannot evaluate at z (e.g. a non-finite value); the
// solver then treats the point as failed.  Implementations are not thread-safe.
#include <span>
#include <vector>

namespace ocplab::core {

struct SparsityPattern {
  std::vector<int> rows;
  std::vector<int> cols;
  [[nodiscard]] int nnz() const { return static_cast<int>(rows.size()); }
  void add(int r, int c) {
    rows.push_back(r);
    cols.push_back(c);
  }
};

class Nlp {
 public:
  virtual ~Nlp() = default;

  [[nodiscard]] virtual int num_variables() const = 0;
  [[nodiscard]] virtual int num_constraints() const = 0;
  virtual void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
                      std::span<double> g_u) const = 0;
  virtual void initial_guess(std::span<double> z) const = 0;

  virtual bool objective(std::span<const double> z, double& f) = 0;
  virtual bool gradient(std::span<const double> z, std::span<double> grad) = 0;
  virtual bool constraints(std::span<const double> z, std::span<double> g) = 0;
  [[nodiscard]] virtual const SparsityPattern& jacobian_structure() const = 0;
  /// Values in the order of jacobian_structure().
  virtual bool jacobian(std::span<const double> z, std::span<double> values) = 0;

  /// False when the NLP offers no exact Hessian (solvers then use quasi-Newton).
  [[nodiscard]] virtual bool has_hessian() const { return false; }
  [[nodiscard]] virtual const SparsityPattern& hessian_structure() const;
  /// Lower triangle of sigma * d2f + sum_i lambda_i d2g_i, in hessian_structure() order.
  virtual bool hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
                       std::span<double> values);
};

}  // namespace ocplab::core
