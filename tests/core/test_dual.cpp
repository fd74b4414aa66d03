#include "core/dual.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace ocplab::ad {
namespace {

using D2 = Dual<double, 2>;

TEST(Dual, ArithmeticMatchesAnalyticDerivatives) {
  const D2 x(1.3, 0);
  const D2 y(-0.7, 1);
  const D2 f = x * y + x / y - 2.0 * x + 3.0 / y - (y - 1.0);
  // df/dx = y + 1/y - 2, df/dy = x - x/y^2 - 3/y^2 - 1
  const double xv = 1.3, yv = -0.7;
  EXPECT_DOUBLE_EQ(f.v, xv * yv + xv / yv - 2 * xv + 3 / yv - (yv - 1));
  EXPECT_NEAR(f.d[0], yv + 1 / yv - 2, 1e-14);
  EXPECT_NEAR(f.d[1], xv - xv / (yv * yv) - 3 / (yv * yv) - 1, 1e-14);
}

TEST(Dual, ElementaryFunctions) {
  const D2 x(0.4, 0);
  EXPECT_NEAR(sqrt(x).d[0], 0.5 / std::sqrt(0.4), 1e-15);
  EXPECT_NEAR(sin(x).d[0], std::cos(0.4), 1e-15);
  EXPECT_NEAR(cos(x).d[0], -std::sin(0.4), 1e-15);
  EXPECT_NEAR(exp(x).d[0], std::exp(0.4), 1e-15);
  EXPECT_NEAR(log(x).d[0], 1 / 0.4, 1e-14);
  EXPECT_NEAR(abs(D2(-0.4, 0)).d[0], -1.0, 0.0);
  const D2 y(0.9, 1);
  const D2 a = atan2(y, x);
  EXPECT_NEAR(a.d[0], -0.9 / (0.81 + 0.16), 1e-15);
  EXPECT_NEAR(a.d[1], 0.4 / (0.81 + 0.16), 1e-15);
}

TEST(Dual, NestedDualGivesSecondDerivatives) {
  using Inner = Dual<double, 1>;
  using Outer = Dual<Inner, 1>;
  // f(x) = x^3 sin(x) at x = 0.8: f'' = 6x sin x + 6x^2 cos x - x^3 sin x
  Outer x;
  x.v = Inner(0.8, 0);
  x.d[0] = Inner(1.0);
  const Outer f = x * x * x * sin(x);
  const double v = 0.8;
  EXPECT_NEAR(f.d[0].d[0], 6 * v * std::sin(v) + 6 * v * v * std::cos(v) - v * v * v * std::sin(v), 1e-13);
  EXPECT_NEAR(f.v.d[0], 3 * v * v * std::sin(v) + v * v * v * std::cos(v), 1e-14);
}

}  // namespace
}  // namespace ocplab::ad
