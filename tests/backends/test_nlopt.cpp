// Derivative-free minimization (closed-loop tuning) on problems with known optima.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "backends/nlopt/derivative_free.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::nlopt {
namespace {

double bowl(const std::vector<double>& x) {  // minimum 3 at (1, -2)
  return 3.0 + (x[0] - 1.0) * (x[0] - 1.0) + 10.0 * (x[1] + 2.0) * (x[1] + 2.0);
}

TEST(DerivativeFree, BothAlgorithmsFindAKnownOptimum) {
  for (const char* alg : {"bobyqa", "cobyla"}) {
    SCOPED_TRACE(alg);
    DerivativeFreeOptions o;
    o.algorithm = alg;
    o.max_evaluations = 400;
    o.x_tolerance = 1e-8;
    o.f_tolerance = 1e-12;
    const DerivativeFreeResult r = minimize(bowl, {3.0, 1.0}, {-5.0, -5.0}, {5.0, 5.0}, o);
    EXPECT_TRUE(r.status.ok()) << r.status.message;
    EXPECT_NEAR(r.x[0], 1.0, 1e-3);
    EXPECT_NEAR(r.x[1], -2.0, 1e-3);
    EXPECT_NEAR(r.f, 3.0, 1e-5);
    EXPECT_EQ(r.history.front().x, (std::vector<double>{3.0, 1.0}));  // the start is evaluated first
    for (const Evaluation& e : r.history) EXPECT_GE(e.f, r.f);  // the best is the best of the history
  }
}

TEST(DerivativeFree, RespectsTheBoxAndTheBudget) {
  DerivativeFreeOptions o;
  o.max_evaluations = 300;
  const DerivativeFreeResult r = minimize(bowl, {0.0, 0.0}, {-1.0, -1.0}, {1.0, 1.0}, o);
  EXPECT_NEAR(r.x[1], -1.0, 1e-4);  // the optimum's y = -2 lies outside: the bound
  EXPECT_NEAR(r.x[0], 1.0, 1e-3);
  for (const Evaluation& e : r.history) {
    for (double v : e.x) {
      EXPECT_GE(v, -1.0);
      EXPECT_LE(v, 1.0);
    }
  }
  o.max_evaluations = 5;
  o.x_tolerance = 0.0;
  o.f_tolerance = 0.0;
  const DerivativeFreeResult short_run = minimize(bowl, {0.0, 0.0}, {-5.0, -5.0}, {5.0, 5.0}, o);
  EXPECT_EQ(short_run.history.size(), 5u);
  EXPECT_EQ(short_run.status.code, core::StatusCode::max_iterations);
}

TEST(DerivativeFree, AFailedEvaluationIsABadPointNotAnError) {
  const auto f = [](const std::vector<double>& x) {
    return x[0] > 2.0 ? std::numeric_limits<double>::quiet_NaN() : (x[0] - 1.5) * (x[0] - 1.5);
  };
  DerivativeFreeOptions o;
  o.max_evaluations = 100;
  const DerivativeFreeResult r = minimize(f, {0.0}, {0.0}, {4.0}, o);  // one parameter: COBYLA
  EXPECT_NEAR(r.x[0], 1.5, 1e-2);
  EXPECT_TRUE(std::isfinite(r.f));
}

TEST(DerivativeFree, BadOptionsNameTheField) {
  DerivativeFreeOptions o;
  o.algorithm = "simplex";
  try {
    (void)minimize(bowl, {0.0, 0.0}, {-1.0, -1.0}, {1.0, 1.0}, o);
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "algorithm");
  }
  EXPECT_THROW((void)minimize(bowl, {0.0, 0.0}, {1.0, -1.0}, {1.0, 1.0}), core::ValidationError);
}

}  // namespace
}  // namespace ocplab::backends::nlopt
