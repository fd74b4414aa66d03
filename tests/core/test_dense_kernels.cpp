#include <gtest/gtest.h>

#include "core/dense_kernels.hpp"

#include <Eigen/Cholesky>

#include <limits>
#include <utility>


namespace ocplab::core {
namespace {

// Restores the fixed-size kernels however a test ends.
struct FixedKernels {
  explicit FixedKernels(bool on) { set_fixed_size_gemm(on); }
  ~FixedKernels() { set_fixed_size_gemm(true); }
  FixedKernels(const FixedKernels&) = delete;
  FixedKernels& operator=(const FixedKernels&) = delete;
};

TEST(DenseKernels, GemmEveryShapeEqualsEigensProductWithAndWithoutTheFixedKernels) {
  // 6 and 12 take the compiled kernels, 5 and 13 the generic product; mixed shapes too.
  const int sizes[] = {5, 6, 12, 13};
  int fixed_shapes = 0;
  for (const bool fixed : {true, false}) {
    const FixedKernels guard(fixed);
    for (int m : sizes)
      for (int n : sizes)
        for (int k : sizes) {
          SCOPED_TRACE(testing::Message() << m << " x " << n << " x " << k << (fixed ? " fixed" : " generic"));
          if (fixed && gemm_has_fixed_kernel(m, n, k)) ++fixed_shapes;
          const Eigen::MatrixXd a = Eigen::MatrixXd::Random(m, k), at = Eigen::MatrixXd::Random(k, m);
          const Eigen::MatrixXd b = Eigen::MatrixXd::Random(k, n), c0 = Eigen::MatrixXd::Random(m, n);
          const Eigen::MatrixXd nn = a * b, tn = at.transpose() * b;
          const double tol = 1e-14 * k;
          Eigen::MatrixXd c = c0;
          gemm_nn(c, a, b, false);
          EXPECT_LT((c - nn).cwiseAbs().maxCoeff(), tol);
          c = c0;
          gemm_nn(c, a, b, true);
          EXPECT_LT((c - c0 - nn).cwiseAbs().maxCoeff(), tol);
          c = c0;
          gemm_tn(c, at, b, false);
          EXPECT_LT((c - tn).cwiseAbs().maxCoeff(), tol);
          c = c0;
          gemm_tn(c, at, b, true);
          EXPECT_LT((c - c0 - tn).cwiseAbs().maxCoeff(), tol);
        }
  }
  EXPECT_EQ(fixed_shapes, 8);  // every (m, n, k) in {6, 12}^3, and nothing else
}

TEST(DenseKernels, GemmTheSwitchSelectsTheGenericPath) {
  EXPECT_TRUE(gemm_has_fixed_kernel(12, 12, 6));
  {
    const FixedKernels guard(false);
    EXPECT_FALSE(gemm_has_fixed_kernel(12, 12, 6));
  }
  EXPECT_TRUE(gemm_has_fixed_kernel(12, 12, 6));
  EXPECT_FALSE(gemm_has_fixed_kernel(12, 13, 6));
  EXPECT_FALSE(gemm_has_fixed_kernel(0, 12, 12));
}

TEST(DenseKernels, GemvEqualsEigensWithAndWithoutTheFixedKernels) {
  for (const bool fixed : {true, false}) {
    const FixedKernels guard(fixed);
    for (const int m : {5, 6, 12, 13})
      for (const int n : {5, 6, 12, 13}) {
        SCOPED_TRACE(testing::Message() << m << " x " << n << (fixed ? " fixed" : " generic"));
        const Eigen::MatrixXd a = Eigen::MatrixXd::Random(m, n);
        const Eigen::VectorXd x = Eigen::VectorXd::Random(n), xt = Eigen::VectorXd::Random(m);
        const Eigen::VectorXd y0 = Eigen::VectorXd::Random(m), yt0 = Eigen::VectorXd::Random(n);
        const double tol = 1e-14 * std::max(m, n);
        Eigen::VectorXd y = y0;
        gemv_n(y, a, x, false);
        EXPECT_LT((y - a * x).cwiseAbs().maxCoeff(), tol);
        y = y0;
        gemv_n(y, a, x, true);
        EXPECT_LT((y - y0 - a * x).cwiseAbs().maxCoeff(), tol);
        Eigen::VectorXd yt = yt0;
        gemv_t(yt, a, xt, false);
        EXPECT_LT((yt - a.transpose() * xt).cwiseAbs().maxCoeff(), tol);
        yt = yt0;
        gemv_t(yt, a, xt, true);
        EXPECT_LT((yt - yt0 - a.transpose() * xt).cwiseAbs().maxCoeff(), tol);
      }
  }
}

TEST(DenseKernels, CholeskySolveEqualsEigensWithAndWithoutTheFixedKernels) {
  for (const bool fixed : {true, false}) {
    const FixedKernels guard(fixed);
    for (const int n : {5, 6, 12, 13}) {
      SCOPED_TRACE(testing::Message() << "n " << n << (fixed ? " fixed" : " generic"));
      const Eigen::MatrixXd a = Eigen::MatrixXd::Random(n, n);
      const Eigen::MatrixXd h = a * a.transpose() + 0.1 * Eigen::MatrixXd::Identity(n, n);
      Eigen::MatrixXd l = h;
      Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(l);  // the factor in l's lower triangle, h above it
      ASSERT_EQ(llt.info(), Eigen::Success);
      const Eigen::LLT<Eigen::MatrixXd> reference(h);
      const Eigen::MatrixXd rhs = Eigen::MatrixXd::Random(n, 12);
      const double tol = 1e-10 * (1.0 + reference.solve(rhs).cwiseAbs().maxCoeff());
      Eigen::MatrixXd x = rhs;
      cholesky_solve_in_place(l, x);
      EXPECT_LT((x - reference.solve(rhs)).cwiseAbs().maxCoeff(), tol);
      Eigen::VectorXd v = rhs.col(3);
      cholesky_solve_in_place(l, v);
      EXPECT_LT((v - reference.solve(rhs.col(3))).cwiseAbs().maxCoeff(), tol);
      // A block with an outer stride (the leftmost 5 columns of a wider matrix).
      Eigen::MatrixXd wide = Eigen::MatrixXd::Random(n, 9), before = wide;
      cholesky_solve_in_place(l, wide.leftCols(5));
      EXPECT_LT((wide.leftCols(5) - reference.solve(before.leftCols(5))).cwiseAbs().maxCoeff(), tol);
      EXPECT_EQ(wide.rightCols(4), before.rightCols(4));
    }
  }
}

TEST(DenseKernels, AllFiniteFindsEveryNanAndInfinity) {
  Eigen::MatrixXd m = Eigen::MatrixXd::Constant(13, 12, 1e308);  // huge but finite: the sum of m * 0 stays 0
  EXPECT_TRUE(all_finite(m));
  EXPECT_TRUE(all_finite(Eigen::MatrixXd(0, 0)));
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                           -std::numeric_limits<double>::infinity()}) {
    for (const auto& [i, j] : {std::pair{0, 0}, std::pair{12, 11}, std::pair{5, 7}}) {
      Eigen::MatrixXd b = m;
      b(i, j) = bad;
      EXPECT_FALSE(all_finite(b)) << bad << " at " << i << ", " << j;
      EXPECT_FALSE(all_finite(b.col(j))) << bad;
    }
  }
}

}  // namespace
}  // namespace ocplab::core
