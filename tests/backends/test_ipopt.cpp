#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/nlp_summary.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {
namespace {

using core::NanOrigin;
using core::StatusCode;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Hock-Schittkowski 71:
//   min x0 x3 (x0 + x1 + x2) + x2  s.t.  x0 x1 x2 x3 >= 25,  sum x_i^2 = 40,  1 <= x <= 5,
// start (1, 5, 5, 1); optimum f* = 17.0140173 at (1, 4.743, 3.82115, 1.37941).
class Hs71 : public core::Nlp {
 public:
  enum class Fault { none, objective_nan, gradient_nan, objective_throws, wrong_gradient };

  explicit Hs71(bool with_hessian = true) : with_hessian_(with_hessian) {
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 4; ++c) jac_.add(r, c);
    }
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c <= r; ++c) hess_.add(r, c);
    }
  }
  Fault fault = Fault::none;

  int num_variables() const override { return 4; }
  int num_constraints() const override { return 2; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
              std::span<double> g_u) const override {
    std::fill(z_l.begin(), z_l.end(), 1.0);
    std::fill(z_u.begin(), z_u.end(), 5.0);
    g_l[0] = 25.0;
    g_u[0] = kInf;
    g_l[1] = g_u[1] = 40.0;
  }
  void initial_guess(std::span<double> z) const override {
    z[0] = 1.0;
    z[1] = 5.0;
    z[2] = 5.0;
    z[3] = 1.0;
  }
  bool objective(std::span<const double> x, double& f) override {
    if (fault == Fault::objective_throws) throw std::runtime_error("model exploded");
    f = fault == Fault::objective_nan ? kNaN : x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2];
    return true;
  }
  bool gradient(std::span<const double> x, std::span<double> grad) override {
    grad[0] = x[3] * (2 * x[0] + x[1] + x[2]);
    grad[1] = x[0] * x[3];
    grad[2] = x[0] * x[3] + 1.0;
    grad[3] = x[0] * (x[0] + x[1] + x[2]);
    if (fault == Fault::gradient_nan) grad[2] = kNaN;
    if (fault == Fault::wrong_gradient) grad[1] *= 1.5;
    return true;
  }
  bool constraints(std::span<const double> x, std::span<double> g) override {
    g[0] = x[0] * x[1] * x[2] * x[3];
    g[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
    return true;
  }
  const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> x, std::span<double> v) override {
    v[0] = x[1] * x[2] * x[3];
    v[1] = x[0] * x[2] * x[3];
    v[2] = x[0] * x[1] * x[3];
    v[3] = x[0] * x[1] * x[2];
    for (int i = 0; i < 4; ++i) v[4 + i] = 2 * x[i];
    return true;
  }
  bool has_hessian() const override { return with_hessian_; }
  const core::SparsityPattern& hessian_structure() const override { return hess_; }
  // Lower triangle row by row: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) (3,1) (3,2) (3,3).
  bool hessian(std::span<const double> x, double s, std::span<const double> l,
               std::span<double> v) override {
    v[0] = s * 2 * x[3] + l[1] * 2;
    v[1] = s * x[3] + l[0] * x[2] * x[3];
    v[2] = l[1] * 2;
    v[3] = s * x[3] + l[0] * x[1] * x[3];
    v[4] = l[0] * x[0] * x[3];
    v[5] = l[1] * 2;
    v[6] = s * (2 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2];
    v[7] = s * x[0] + l[0] * x[0] * x[2];
    v[8] = s * x[0] + l[0] * x[0] * x[1];
    v[9] = l[1] * 2;
    return true;
  }

 private:
  bool with_hessian_;
  core::SparsityPattern jac_, hess_;
};

// Chained Rosenbrock, n variables, unconstrained, tridiagonal Hessian:
//   f = sum_{i<n-1} 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2, global minimum 0 at x = 1.
// Start x_i = -1.2 (reaches the global minimum; the alternating start (-1.2, 1, ...) ends in
// the local minimum f = 3.98662 near x_0 = -1).
class ChainedRosenbrock : public core::Nlp {
 public:
  explicit ChainedRosenbrock(int n) : n_(n) {
    for (int i = 0; i < n_; ++i) {
      hess_.add(i, i);
      if (i + 1 < n_) hess_.add(i + 1, i);
    }
  }
  int num_variables() const override { return n_; }
  int num_constraints() const override { return 0; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double>,
              std::span<double>) const override {
    std::fill(z_l.begin(), z_l.end(), -kInf);
    std::fill(z_u.begin(), z_u.end(), kInf);
  }
  void initial_guess(std::span<double> z) const override {
    for (int i = 0; i < n_; ++i) z[i] = -1.2;
  }
  bool objective(std::span<const double> x, double& f) override {
    f = 0.0;
    for (int i = 0; i + 1 < n_; ++i) {
      f += 100 * std::pow(x[i + 1] - x[i] * x[i], 2) + std::pow(1 - x[i], 2);
    }
    return true;
  }
  bool gradient(std::span<const double> x, std::span<double> g) override {
    std::fill(g.begin(), g.end(), 0.0);
    for (int i = 0; i + 1 < n_; ++i) {
      const double r = x[i + 1] - x[i] * x[i];
      g[i] += -400 * r * x[i] - 2 * (1 - x[i]);
      g[i + 1] += 200 * r;
    }
    return true;
  }
  bool constraints(std::span<const double>, std::span<double>) override { return true; }
  const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double>, std::span<double>) override { return true; }
  bool has_hessian() const override { return true; }
  const core::SparsityPattern& hessian_structure() const override { return hess_; }
  bool hessian(std::span<const double> x, double s, std::span<const double>,
               std::span<double> v) override {
    std::fill(v.begin(), v.end(), 0.0);
    // Entry k of hess_: (i,i) at 2i, (i+1,i) at 2i+1.
    for (int i = 0; i + 1 < n_; ++i) {
      v[2 * i] += s * (1200 * x[i] * x[i] - 400 * x[i + 1] + 2);
      v[2 * i + 1] += s * (-400 * x[i]);
      v[2 * (i + 1)] += s * 200;
    }
    return true;
  }

 private:
  int n_;
  core::SparsityPattern jac_, hess_;
};

// min (x-1)^2 + (y-1)^2  s.t.  x^2 + y^2 <= 1,  x + y >= 3: infeasible.
class Infeasible : public core::Nlp {
 public:
  Infeasible() {
    jac_.add(0, 0);
    jac_.add(0, 1);
    jac_.add(1, 0);
    jac_.add(1, 1);
    hess_.add(0, 0);
    hess_.add(1, 1);
  }
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 2; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
              std::span<double> g_u) const override {
    std::fill(z_l.begin(), z_l.end(), -kInf);
    std::fill(z_u.begin(), z_u.end(), kInf);
    g_l[0] = -kInf;
    g_u[0] = 1.0;
    g_l[1] = 3.0;
    g_u[1] = kInf;
  }
  void initial_guess(std::span<double> z) const override {
    z[0] = 0.5;
    z[1] = 0.2;
  }
  bool objective(std::span<const double> x, double& f) override {
    f = std::pow(x[0] - 1, 2) + std::pow(x[1] - 1, 2);
    return true;
  }
  bool gradient(std::span<const double> x, std::span<double> g) override {
    g[0] = 2 * (x[0] - 1);
    g[1] = 2 * (x[1] - 1);
    return true;
  }
  bool constraints(std::span<const double> x, std::span<double> g) override {
    g[0] = x[0] * x[0] + x[1] * x[1];
    g[1] = x[0] + x[1];
    return true;
  }
  const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> x, std::span<double> v) override {
    v[0] = 2 * x[0];
    v[1] = 2 * x[1];
    v[2] = 1.0;
    v[3] = 1.0;
    return true;
  }
  bool has_hessian() const override { return true; }
  const core::SparsityPattern& hessian_structure() const override { return hess_; }
  bool hessian(std::span<const double>, double s, std::span<const double> l,
               std::span<double> v) override {
    v[0] = 2 * s + 2 * l[0];
    v[1] = 2 * s + 2 * l[0];
    return true;
  }

 private:
  core::SparsityPattern jac_, hess_;
};

// min (x-2)^2 + (y-1)^2 with y fixed at 0 by z_l == z_u and x in [-10, 10]; optimum (2, 0),
// the fixed bound's multiplier is z_U[1] = -df/dy = 2.  `bad_bounds` makes z_l[1] > z_u[1].
class FixedVariable : public core::Nlp {
 public:
  bool bad_bounds = false;
  int num_variables() const override { return 2; }
  int num_constraints() const override { return 0; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double>,
              std::span<double>) const override {
    z_l[0] = -10.0;
    z_u[0] = 10.0;
    z_l[1] = bad_bounds ? 1.0 : 0.0;
    z_u[1] = 0.0;
  }
  void initial_guess(std::span<double> z) const override {
    z[0] = 0.0;
    z[1] = 0.0;
  }
  bool objective(std::span<const double> x, double& f) override {
    f = std::pow(x[0] - 2, 2) + std::pow(x[1] - 1, 2);
    return true;
  }
  bool gradient(std::span<const double> x, std::span<double> g) override {
    g[0] = 2 * (x[0] - 2);
    g[1] = 2 * (x[1] - 1);
    return true;
  }
  bool constraints(std::span<const double>, std::span<double>) override { return true; }
  const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double>, std::span<double>) override { return true; }

 private:
  core::SparsityPattern jac_;
};

// One variable, two equality constraints x = 1 and x^2 = 1: too few degrees of freedom.
class TooManyEqualities : public core::Nlp {
 public:
  TooManyEqualities() {
    jac_.add(0, 0);
    jac_.add(1, 0);
  }
  int num_variables() const override { return 1; }
  int num_constraints() const override { return 2; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
              std::span<double> g_u) const override {
    z_l[0] = -kInf;
    z_u[0] = kInf;
    g_l[0] = g_u[0] = 1.0;
    g_l[1] = g_u[1] = 1.0;
  }
  void initial_guess(std::span<double> z) const override { z[0] = 2.0; }
  bool objective(std::span<const double> x, double& f) override {
    f = x[0];
    return true;
  }
  bool gradient(std::span<const double>, std::span<double> g) override {
    g[0] = 1.0;
    return true;
  }
  bool constraints(std::span<const double> x, std::span<double> g) override {
    g[0] = x[0];
    g[1] = x[0] * x[0];
    return true;
  }
  const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> x, std::span<double> v) override {
    v[0] = 1.0;
    v[1] = 2 * x[0];
    return true;
  }

 private:
  core::SparsityPattern jac_;
};

// HS71 with a Hessian structure entry above the diagonal (invalid).
class Hs71UpperHessian : public Hs71 {
 public:
  Hs71UpperHessian() { upper_.add(0, 1); }
  const core::SparsityPattern& hessian_structure() const override { return upper_; }

 private:
  core::SparsityPattern upper_;
};

// HS71 with a NaN in the initial guess.
class Hs71NanStart : public Hs71 {
 public:
  void initial_guess(std::span<double> z) const override {
    Hs71::initial_guess(z);
    z[2] = kNaN;
  }
};

void expect_hs71_optimum(const NlpSolution& s, double tol) {
  ASSERT_EQ(s.z.size(), 4u);
  EXPECT_NEAR(s.z[0], 1.0, tol);
  EXPECT_NEAR(s.z[1], 4.7429996, tol);
  EXPECT_NEAR(s.z[2], 3.8211499, tol);
  EXPECT_NEAR(s.z[3], 1.3794082, tol);
}

// Stationarity of the Lagrangian, grad f + J^T lambda - z_L + z_U, max norm.
double stationarity(core::Nlp& nlp, const NlpSolution& s) {
  std::vector<double> r(s.z.size());
  nlp.gradient(s.z, r);
  const core::SparsityPattern& p = nlp.jacobian_structure();
  std::vector<double> jac(static_cast<std::size_t>(p.nnz()));
  nlp.jacobian(s.z, jac);
  for (std::size_t k = 0; k < jac.size(); ++k) r[p.cols[k]] += jac[k] * s.lambda[p.rows[k]];
  double worst = 0.0;
  for (std::size_t i = 0; i < r.size(); ++i) {
    worst = std::max(worst, std::abs(r[i] - s.z_lower_multipliers[i] + s.z_upper_multipliers[i]));
  }
  return worst;
}

TEST(IpoptStatusTable, EveryReturnCodeIsMappedAndOnlySolveSucceededIsSuccess) {
  const std::map<int, StatusCode> expected{{0, StatusCode::success},
                                           {1, StatusCode::acceptable},
                                           {2, StatusCode::locally_infeasible},
                                           {3, StatusCode::no_progress},
                                           {4, StatusCode::diverged},
                                           {5, StatusCode::timeout},
                                           {6, StatusCode::acceptable},
                                           {-1, StatusCode::max_iterations},
                                           {-2, StatusCode::no_progress},
                                           {-3, StatusCode::no_progress},
                                           {-4, StatusCode::timeout},
                                           {-10, StatusCode::invalid_input},
                                           {-11, StatusCode::invalid_input},
                                           {-12, StatusCode::invalid_input},
                                           {-13, StatusCode::nan_detected},
                                           {-100, StatusCode::internal_error},
                                           {-101, StatusCode::internal_error},
                                           {-102, StatusCode::internal_error},
                                           {-199, StatusCode::internal_error}};
  const std::vector<int> codes = ipopt_return_codes();
  EXPECT_EQ(codes.size(), expected.size());
  for (int code : codes) {
    const core::Status s = map_ipopt_status(code);
    ASSERT_TRUE(expected.count(code)) << code;
    EXPECT_EQ(s.code, expected.at(code)) << s.message;
    EXPECT_EQ(s.native_code, code);
    EXPECT_FALSE(s.message.empty());
  }
  for (int unknown : {7, -5, -200, 42}) {
    EXPECT_EQ(map_ipopt_status(unknown).code, StatusCode::internal_error) << unknown;
  }
}

TEST(IpoptSolver, Hs71ExactHessianReachesTheKnownOptimum) {
  Hs71 nlp;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  ASSERT_EQ(summary.status.code, StatusCode::success) << core::describe(summary.status);
  EXPECT_EQ(summary.hessian_approximation, "exact");
  EXPECT_NEAR(summary.cost, 17.0140173, 1e-6);
  expect_hs71_optimum(s, 1e-5);
  EXPECT_LE(summary.c_max, 1e-6);
  EXPECT_LE(summary.kkt, 1e-6);
  EXPECT_LE(stationarity(nlp, s), 1e-6);
  EXPECT_NEAR(s.lambda[0], -0.55229366, 1e-5);  // g0 held at its lower bound: lambda <= 0
  EXPECT_NEAR(s.lambda[1], 0.16146856, 1e-5);
  EXPECT_NEAR(s.z_lower_multipliers[0], 1.08787121, 1e-5);
  EXPECT_GT(summary.iterations, 0);
  EXPECT_EQ(summary.iteration_log.size(), static_cast<std::size_t>(summary.iterations) + 1);
  EXPECT_EQ(summary.iteration_log.front().iteration, 0);
  EXPECT_GT(summary.function_evaluations, 0);
  EXPECT_GT(summary.derivative_evaluations, 0);
  EXPECT_NE(summary.brief_report().find("ipopt: success"), std::string::npos)
      << summary.brief_report();
  EXPECT_NE(summary.full_report().find("Solve_Succeeded"), std::string::npos)
      << summary.full_report();
}

TEST(IpoptSolver, Hs71LimitedMemoryReachesTheKnownOptimum) {
  Hs71 nlp;
  IpoptOptions options;
  options.hessian_approximation = "limited-memory";
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, options, s);
  ASSERT_TRUE(summary.status.ok()) << core::describe(summary.status);
  EXPECT_EQ(summary.hessian_approximation, "limited-memory");
  EXPECT_NEAR(summary.cost, 17.0140173, 1e-6);
  expect_hs71_optimum(s, 1e-4);
}

TEST(IpoptSolver, ExactWithoutHessianFallsBackToLimitedMemoryAndSaysSo) {
  Hs71 nlp(/*with_hessian=*/false);
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  ASSERT_TRUE(summary.status.ok()) << core::describe(summary.status);
  EXPECT_EQ(summary.hessian_approximation, "limited-memory");
  EXPECT_NE(summary.status.message.find("limited-memory"), std::string::npos)
      << summary.status.message;
  expect_hs71_optimum(s, 1e-4);
}

TEST(IpoptSolver, ChainedRosenbrock200WithSparseHessian) {
  ChainedRosenbrock nlp(200);
  ASSERT_EQ(nlp.hessian_structure().nnz(), 2 * 200 - 1);
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  ASSERT_EQ(summary.status.code, StatusCode::success) << core::describe(summary.status);
  ASSERT_EQ(s.z.size(), 200u);
  EXPECT_LE(summary.cost, 1e-12);
  for (double x : s.z) EXPECT_NEAR(x, 1.0, 1e-6);
  EXPECT_EQ(summary.c_max, 0.0);  // no bounds, no constraints
}

TEST(IpoptSolver, DerivativeCheckerPassesOnHs71AndCatchesAWrongGradient) {
  Hs71 nlp;
  IpoptOptions options;
  options.derivative_test = "second-order";
  NlpSolution s;
  const NlpSummary good = solve_with_ipopt(nlp, options, s);
  EXPECT_EQ(good.status.code, StatusCode::success) << core::describe(good.status);
  EXPECT_EQ(good.derivative_test_errors, 0) << good.derivative_test_output;

  nlp.fault = Hs71::Fault::wrong_gradient;
  const NlpSummary bad = solve_with_ipopt(nlp, options, s);
  EXPECT_GT(bad.derivative_test_errors, 0);
  EXPECT_NE(bad.derivative_test_output.find("grad_f"), std::string::npos)
      << bad.derivative_test_output;
  const NlpSummary not_run;
  EXPECT_EQ(not_run.derivative_test_errors, -1);
}

TEST(IpoptSolver, InfeasibleProblemIsLocallyInfeasibleWithItsViolationMeasured) {
  Infeasible nlp;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::locally_infeasible) << core::describe(summary.status);
  EXPECT_EQ(summary.status.native_code, 2);
  ASSERT_EQ(s.z.size(), 2u);
  // The closest the two constraints get: c_max = max(x^2 + y^2 - 1, 3 - x - y) > 0.
  const double expected = std::max(s.z[0] * s.z[0] + s.z[1] * s.z[1] - 1.0, 3.0 - s.z[0] - s.z[1]);
  EXPECT_GT(summary.c_max, 0.1);
  EXPECT_NEAR(summary.c_max, expected, 1e-12);
}

TEST(IpoptSolver, MaxIterTwoStopsWithMaxIterationsAndAnInfeasiblePointsCmax) {
  Hs71 nlp;
  IpoptOptions options;
  options.max_iter = 2;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, options, s);
  EXPECT_EQ(summary.status.code, StatusCode::max_iterations) << core::describe(summary.status);
  EXPECT_EQ(summary.iterations, 2);
  ASSERT_EQ(s.z.size(), 4u);
  std::vector<double> g(2);
  nlp.constraints(s.z, g);
  double expected = std::max({25.0 - g[0], std::abs(g[1] - 40.0), 0.0});
  for (double x : s.z) expected = std::max({expected, 1.0 - x, x - 5.0});
  EXPECT_GT(summary.c_max, 1e-6);  // deliberately not converged: violated
  EXPECT_NEAR(summary.c_max, expected, 1e-12 * std::max(1.0, expected));
  double f = 0.0;
  nlp.objective(s.z, f);
  EXPECT_EQ(summary.cost, f);
}

TEST(NlpSummary, MaxConstraintViolationOnAHandMadePoint) {
  const std::vector<double> z{0.0, 5.0, 2.0}, z_l{1.0, -kInf, -kInf}, z_u{kInf, 4.5, kInf};
  const std::vector<double> g{3.0, -1.0}, g_l{0.0, 1.0}, g_u{1.0, 1.0};
  // Violations: z0 1.0 below, z1 0.5 above, g0 2.0 above, g1 2.0 below (equality).
  EXPECT_EQ(max_constraint_violation(z, z_l, z_u, g, g_l, g_u), 2.0);
  const std::vector<double> g_ok{0.5, 1.0};
  EXPECT_EQ(max_constraint_violation(z, z_l, z_u, g_ok, g_l, g_u), 1.0);
  const std::vector<double> g_nan{kNaN, 1.0};
  EXPECT_TRUE(std::isnan(max_constraint_violation(z, z_l, z_u, g_nan, g_l, g_u)));
  EXPECT_THROW((void)max_constraint_violation(z, z_l, z_u, g, g_l, std::vector<double>{1.0}),
               std::invalid_argument);
}

TEST(IpoptSolver, NanObjectiveIsNanDetectedFromTheModel) {
  Hs71 nlp;
  nlp.fault = Hs71::Fault::objective_nan;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  // Ipopt 3.11 stops with Invalid_Number_Detected (-13) when f fails at the starting point.
  EXPECT_EQ(summary.status.code, StatusCode::nan_detected) << core::describe(summary.status);
  EXPECT_EQ(summary.status.nan_origin, NanOrigin::model);
  EXPECT_EQ(summary.status.native_code, -13);
  EXPECT_NE(summary.status.message.find("objective returned nan"), std::string::npos)
      << summary.status.message;
}

TEST(IpoptSolver, NanGradientIsNanDetectedFromTheDerivative) {
  Hs71 nlp;
  nlp.fault = Hs71::Fault::gradient_nan;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::nan_detected) << core::describe(summary.status);
  EXPECT_EQ(summary.status.nan_origin, NanOrigin::derivative);
  EXPECT_NE(summary.status.message.find("gradient returned nan at entry 2"), std::string::npos)
      << summary.status.message;
}

TEST(IpoptSolver, ThrowingCallbackIsCaughtAndReported) {
  Hs71 nlp;
  nlp.fault = Hs71::Fault::objective_throws;
  NlpSolution s;
  NlpSummary summary;
  EXPECT_NO_THROW(summary = solve_with_ipopt(nlp, IpoptOptions{}, s));
  EXPECT_FALSE(summary.status.ok());
  EXPECT_EQ(summary.status.code, StatusCode::internal_error) << core::describe(summary.status);
  EXPECT_NE(summary.status.message.find("threw: model exploded"), std::string::npos)
      << summary.status.message;
}

TEST(IpoptSolver, AFailureDoesNotStick) {
  Hs71 nlp;
  NlpSolution s;
  nlp.fault = Hs71::Fault::objective_nan;
  EXPECT_FALSE(solve_with_ipopt(nlp, IpoptOptions{}, s).status.ok());
  Infeasible infeasible;
  EXPECT_FALSE(solve_with_ipopt(infeasible, IpoptOptions{}, s).status.ok());
  nlp.fault = Hs71::Fault::none;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::success) << core::describe(summary.status);
  expect_hs71_optimum(s, 1e-5);
}

TEST(IpoptSolver, WarmStartFromTheSolutionConvergesInAtMostThreeIterations) {
  Hs71 nlp;
  NlpSolution cold;
  const NlpSummary first = solve_with_ipopt(nlp, IpoptOptions{}, cold);
  ASSERT_EQ(first.status.code, StatusCode::success);
  IpoptOptions options;
  options.warm_start = true;
  NlpSolution warm;
  const NlpSummary second = solve_with_ipopt(nlp, options, warm, &cold);
  EXPECT_EQ(second.status.code, StatusCode::success) << core::describe(second.status);
  EXPECT_LE(second.iterations, 3);
  EXPECT_LT(second.iterations, first.iterations);
  expect_hs71_optimum(warm, 1e-5);
  EXPECT_NEAR(warm.lambda[0], cold.lambda[0], 1e-6);
}

TEST(IpoptSolver, FixedVariableKeepsItsValueAndGetsItsMultiplier) {
  FixedVariable nlp;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, IpoptOptions{}, s);
  ASSERT_EQ(summary.status.code, StatusCode::success) << core::describe(summary.status);
  EXPECT_NEAR(s.z[0], 2.0, 1e-7);
  EXPECT_EQ(s.z[1], 0.0);
  EXPECT_NEAR(s.z_upper_multipliers[1], 2.0, 1e-7);
  EXPECT_EQ(s.z_lower_multipliers[1], 0.0);
  EXPECT_LE(stationarity(nlp, s), 1e-7);
}

TEST(IpoptSolver, WallClockLimitIsATimeout) {
  ChainedRosenbrock nlp(200);
  IpoptOptions options;
  options.max_wall_time_s = 1e-9;
  NlpSolution s;
  const NlpSummary summary = solve_with_ipopt(nlp, options, s);
  EXPECT_EQ(summary.status.code, StatusCode::timeout) << core::describe(summary.status);
}

TEST(IpoptOptions, DefaultsAreValidAndBadFieldsAreNamed) {
  std::string error;
  EXPECT_TRUE(IpoptOptions{}.is_valid(&error)) << error;

  IpoptOptions o;
  o.tol = 0.0;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_EQ(error.rfind("tol:", 0), 0u) << error;

  o = IpoptOptions{};
  o.linear_solver = "ma57";
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_EQ(error.rfind("linear_solver:", 0), 0u) << error;
  EXPECT_NE(error.find("\"ma57\" is not available"), std::string::npos) << error;
  try {
    core::require_valid("solver.ipopt", o);
    ADD_FAILURE() << "require_valid accepted ma57";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "solver.ipopt.linear_solver");
  }

  o = IpoptOptions{};
  o.hessian_approximation = "bfgs";
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_EQ(error.rfind("hessian_approximation:", 0), 0u) << error;

  o = IpoptOptions{};
  o.max_wall_time_s = -1.0;
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_EQ(error.rfind("max_wall_time_s:", 0), 0u) << error;
}

TEST(IpoptOptions, ExtraOptionsAreJudgedByIpopt) {
  std::string error;
  IpoptOptions o;
  o.extra = {
      {"mu_strategy", std::string("adaptive")}, {"bound_push", 1e-3}, {"acceptable_iter", 10}};
  EXPECT_TRUE(o.is_valid(&error)) << error;

  o.extra.push_back({"not_an_ipopt_option", 1});
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_EQ(error.rfind("extra[3]:", 0), 0u) << error;
  EXPECT_NE(error.find("not_an_ipopt_option"), std::string::npos) << error;

  o.extra = {{"mu_strategy", std::string("sideways")}};
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("sideways"), std::string::npos) << error;

  o.extra = {{"max_iter", 5}};
  EXPECT_FALSE(o.is_valid(&error));
  EXPECT_NE(error.find("typed field"), std::string::npos) << error;
}

TEST(IpoptSolver, InvalidOptionsAreInvalidInputNamingTheField) {
  Hs71 nlp;
  NlpSolution s;
  IpoptOptions o;
  o.tol = -1.0;
  NlpSummary summary = solve_with_ipopt(nlp, o, s);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input);
  EXPECT_EQ(summary.status.message.rfind("options.tol:", 0), 0u) << summary.status.message;

  o = IpoptOptions{};
  o.linear_solver = "ma57";
  summary = solve_with_ipopt(nlp, o, s);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input);
  EXPECT_NE(summary.status.message.find("linear_solver: \"ma57\""), std::string::npos)
      << summary.status.message;

  o = IpoptOptions{};
  o.extra = {{"definitely_unknown_option", 2.0}};
  summary = solve_with_ipopt(nlp, o, s);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input);
  EXPECT_NE(summary.status.message.find("definitely_unknown_option"), std::string::npos)
      << summary.status.message;
  EXPECT_TRUE(s.z.empty());
}

TEST(IpoptSolver, InvalidProblemsAreRejectedBeforeIpoptRuns) {
  NlpSolution s;
  FixedVariable crossed;
  crossed.bad_bounds = true;
  NlpSummary summary = solve_with_ipopt(crossed, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input);
  EXPECT_EQ(summary.status.message.rfind("nlp.z_l[1]: exceeds z_u[1]", 0), 0u)
      << summary.status.message;

  Hs71UpperHessian upper;
  summary = solve_with_ipopt(upper, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input);
  EXPECT_NE(summary.status.message.find("hessian_structure[0]"), std::string::npos)
      << summary.status.message;

  Hs71NanStart nan_start;
  summary = solve_with_ipopt(nan_start, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::nan_detected);
  EXPECT_EQ(summary.status.nan_origin, NanOrigin::input);
  EXPECT_NE(summary.status.message.find("nlp.initial_guess[2]"), std::string::npos)
      << summary.status.message;

  TooManyEqualities overdetermined;
  summary = solve_with_ipopt(overdetermined, IpoptOptions{}, s);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input) << core::describe(summary.status);
  EXPECT_EQ(summary.status.native_code, -10);

  Hs71 nlp;
  NlpSolution warm;
  warm.z = {1.0, 2.0};
  summary = solve_with_ipopt(nlp, IpoptOptions{}, s, &warm);
  EXPECT_EQ(summary.status.code, StatusCode::invalid_input);
  EXPECT_EQ(summary.status.message.rfind("warm.z:", 0), 0u) << summary.status.message;
}

TEST(IpoptSolver, PrintLevelZeroIsSilentAndAPositiveLevelPrints) {
  Hs71 nlp;
  NlpSolution s;
  IpoptOptions quiet;
  quiet.derivative_test = "second-order";
  testing::internal::CaptureStdout();
  const NlpSummary summary = solve_with_ipopt(nlp, quiet, s);
  Infeasible infeasible;
  (void)solve_with_ipopt(infeasible, IpoptOptions{}, s);
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(summary.status.code, StatusCode::success);
  EXPECT_EQ(out, "");

  IpoptOptions loud;
  loud.print_level = 3;
  testing::internal::CaptureStdout();
  (void)solve_with_ipopt(nlp, loud, s);
  const std::string printed = testing::internal::GetCapturedStdout();
  EXPECT_NE(printed.find("EXIT"), std::string::npos);
  EXPECT_EQ(printed.find("Ipopt is released as open source"), std::string::npos);  // no banner
}

}  // namespace
}  // namespace ocplab::backends
