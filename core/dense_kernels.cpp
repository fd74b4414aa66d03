#include "core/dense_kernels.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <cassert>

namespace ocplab::core {
namespace {

std::atomic<bool> fixed_enabled{true};

// Sizes with a compiled kernel: 6 and 12 in every dimension (8 shapes per form).
constexpr int size_code(Eigen::Index s) { return s == 6 ? 0 : s == 12 ? 1 : -1; }

// dst = e (add false) or dst += e (add true), without a temporary (e must not alias dst).
template <class Dst, class Expr>
void store(Dst&& dst, const Expr& e, bool add) {
  if (add) {
    dst.noalias() += e;
  } else {
    dst.noalias() = e;
  }
}

template <int M, int N, int K>
void nn_fixed(double* c, const double* a, const double* b, bool add) {
  const Eigen::Map<const Eigen::Matrix<double, M, K>> am(a);
  const Eigen::Map<const Eigen::Matrix<double, K, N>> bm(b);
  store(Eigen::Map<Eigen::Matrix<double, M, N>>(c), am.lazyProduct(bm), add);
}

template <int M, int N, int K>
void tn_fixed(double* c, const double* a, const double* b, bool add) {
  const Eigen::Map<const Eigen::Matrix<double, K, M>> am(a);
  const Eigen::Map<const Eigen::Matrix<double, K, N>> bm(b);
  store(Eigen::Map<Eigen::Matrix<double, M, N>>(c), am.transpose().lazyProduct(bm), add);
}

using Kernel = void (*)(double*, const double*, const double*, bool);

// Indexed by (m << 2) | (n << 1) | k with 0 = 6, 1 = 12 (kernel_index).
constexpr std::array<Kernel, 8> kNn = {&nn_fixed<6, 6, 6>,   &nn_fixed<6, 6, 12>,  &nn_fixed<6, 12, 6>,
                                       &nn_fixed<6, 12, 12>, &nn_fixed<12, 6, 6>,  &nn_fixed<12, 6, 12>,
                                       &nn_fixed<12, 12, 6>, &nn_fixed<12, 12, 12>};
constexpr std::array<Kernel, 8> kTn = {&tn_fixed<6, 6, 6>,   &tn_fixed<6, 6, 12>,  &tn_fixed<6, 12, 6>,
                                       &tn_fixed<6, 12, 12>, &tn_fixed<12, 6, 6>,  &tn_fixed<12, 6, 12>,
                                       &tn_fixed<12, 12, 6>, &tn_fixed<12, 12, 12>};

int kernel_index(Eigen::Index m, Eigen::Index n, Eigen::Index k) {
  if (!fixed_enabled.load(std::memory_order_relaxed)) return -1;
  const int cm = size_code(m), cn = size_code(n), ck = size_code(k);
  if (cm < 0 || cn < 0 || ck < 0) return -1;
  return (cm << 2) | (cn << 1) | ck;
}

// Matrix-vector products, (rows, cols) of a in {6, 12}^2: index (rows << 1) | cols.
template <int M, int N>
void gemv_n_fixed(double* y, const double* a, const double* x, bool add) {
  const Eigen::Map<const Eigen::Matrix<double, M, N>> am(a);
  const Eigen::Map<const Eigen::Matrix<double, N, 1>> xm(x);
  store(Eigen::Map<Eigen::Matrix<double, M, 1>>(y), am.lazyProduct(xm), add);
}
template <int M, int N>
void gemv_t_fixed(double* y, const double* a, const double* x, bool add) {
  const Eigen::Map<const Eigen::Matrix<double, M, N>> am(a);
  const Eigen::Map<const Eigen::Matrix<double, M, 1>> xm(x);
  store(Eigen::Map<Eigen::Matrix<double, N, 1>>(y), am.transpose().lazyProduct(xm), add);
}
constexpr std::array<Kernel, 4> kGemvN = {&gemv_n_fixed<6, 6>, &gemv_n_fixed<6, 12>, &gemv_n_fixed<12, 6>,
                                          &gemv_n_fixed<12, 12>};
constexpr std::array<Kernel, 4> kGemvT = {&gemv_t_fixed<6, 6>, &gemv_t_fixed<6, 12>, &gemv_t_fixed<12, 6>,
                                          &gemv_t_fixed<12, 12>};
int gemv_index(Eigen::Index rows, Eigen::Index cols) {
  if (!fixed_enabled.load(std::memory_order_relaxed)) return -1;
  const int r = size_code(rows), c = size_code(cols);
  return r < 0 || c < 0 ? -1 : (r << 1) | c;
}

// Forward then back substitution with N known (the loops over rows unroll). A single
// column is solved in place; several are solved on a transposed copy (rows of x
// contiguous), so that each step is one vectorized axpy across the columns.
template <int N>
void cholesky_solve_fixed(const double* l, double* x, Eigen::Index cols, Eigen::Index stride) {
  double inv[N];
  for (int i = 0; i < N; ++i) inv[i] = 1.0 / l[i + N * i];
  if (cols == 1) {
    for (int i = 0; i < N; ++i) {
      double v = x[i];
      for (int k = 0; k < i; ++k) v -= l[i + N * k] * x[k];
      x[i] = v * inv[i];
    }
    for (int i = N - 1; i >= 0; --i) {
      double v = x[i];
      for (int k = i + 1; k < N; ++k) v -= l[k + N * i] * x[k];
      x[i] = v * inv[i];
    }
    return;
  }
  constexpr int kBlock = 32;  // columns per transposed block
  alignas(32) double t[N][kBlock];
  for (Eigen::Index j0 = 0; j0 < cols; j0 += kBlock) {
    const int m = static_cast<int>(std::min<Eigen::Index>(kBlock, cols - j0));
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < N; ++i) t[i][j] = x[i + stride * (j0 + j)];
    for (int i = 0; i < N; ++i) {
      for (int k = 0; k < i; ++k) {
        const double lik = l[i + N * k];
        for (int j = 0; j < m; ++j) t[i][j] -= lik * t[k][j];
      }
      for (int j = 0; j < m; ++j) t[i][j] *= inv[i];
    }
    for (int i = N - 1; i >= 0; --i) {
      for (int k = i + 1; k < N; ++k) {
        const double lki = l[k + N * i];
        for (int j = 0; j < m; ++j) t[i][j] -= lki * t[k][j];
      }
      for (int j = 0; j < m; ++j) t[i][j] *= inv[i];
    }
    for (int j = 0; j < m; ++j)
      for (int i = 0; i < N; ++i) x[i + stride * (j0 + j)] = t[i][j];
  }
}

bool cholesky_fixed(const Eigen::MatrixXd& l, double* x, Eigen::Index cols, Eigen::Index stride) {
  if (!fixed_enabled.load(std::memory_order_relaxed)) return false;
  if (l.rows() == 6) {
    cholesky_solve_fixed<6>(l.data(), x, cols, stride);
  } else if (l.rows() == 12) {
    cholesky_solve_fixed<12>(l.data(), x, cols, stride);
  } else {
    return false;
  }
  return true;
}

}  // namespace

void cholesky_solve_in_place(const Eigen::MatrixXd& l, Eigen::Ref<Eigen::MatrixXd> x) {
  assert(l.rows() == l.cols() && x.rows() == l.rows());
  if (x.cols() == 0 || cholesky_fixed(l, x.data(), x.cols(), x.outerStride())) return;
  l.triangularView<Eigen::Lower>().solveInPlace(x);
  l.triangularView<Eigen::Lower>().adjoint().solveInPlace(x);
}

void gemv_n(Eigen::Ref<Eigen::VectorXd> y, const Eigen::MatrixXd& a, const Eigen::Ref<const Eigen::VectorXd>& x,
            bool add) {
  assert(a.cols() == x.size() && a.rows() == y.size());
  const int i = gemv_index(a.rows(), a.cols());
  if (i >= 0) {
    kGemvN[static_cast<std::size_t>(i)](y.data(), a.data(), x.data(), add);
  } else {
    store(y, a * x, add);
  }
}

void gemv_t(Eigen::Ref<Eigen::VectorXd> y, const Eigen::MatrixXd& a, const Eigen::Ref<const Eigen::VectorXd>& x,
            bool add) {
  assert(a.rows() == x.size() && a.cols() == y.size());
  const int i = gemv_index(a.rows(), a.cols());
  if (i >= 0) {
    kGemvT[static_cast<std::size_t>(i)](y.data(), a.data(), x.data(), add);
  } else {
    store(y, a.transpose() * x, add);
  }
}

bool gemm_has_fixed_kernel(Eigen::Index m, Eigen::Index n, Eigen::Index k) { return kernel_index(m, n, k) >= 0; }

void set_fixed_size_gemm(bool enabled) { fixed_enabled.store(enabled, std::memory_order_relaxed); }

void gemm_nn(Eigen::MatrixXd& c, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool add) {
  assert(a.cols() == b.rows() && c.rows() == a.rows() && c.cols() == b.cols());
  const int i = kernel_index(a.rows(), b.cols(), a.cols());
  if (i >= 0) {
    kNn[static_cast<std::size_t>(i)](c.data(), a.data(), b.data(), add);
  } else {
    store(c, a * b, add);
  }
}

void gemm_tn(Eigen::MatrixXd& c, const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, bool add) {
  assert(a.rows() == b.rows() && c.rows() == a.cols() && c.cols() == b.cols());
  const int i = kernel_index(a.cols(), b.cols(), a.rows());
  if (i >= 0) {
    kTn[static_cast<std::size_t>(i)](c.data(), a.data(), b.data(), add);
  } else {
    store(c, a.transpose() * b, add);
  }
}

}  // namespace ocplab::core
