#include <gtest/gtest.h>

#include "core/dense_kernels.hpp"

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
