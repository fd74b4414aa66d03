#include "backends/altro/projection.hpp"

#include <cholmod.h>

#include <algorithm>
#include <cmath>
#include <vector>
#include <cstdio>
#include <cstdlib>

#include "backends/altro/altro_solver.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::altro {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }
constexpr double kBeta = 1e-10;           // diagonal shift of M M^T (rank-deficient active sets)
constexpr double kMetricFloor = 1e-6;     // H >= floor * max diag(H)
constexpr int kMaxBacktracks = 8;
}  // namespace

struct ActiveSetProjection::Impl {
  AltroSolver& solver;
  cholmod_common common{};
  explicit Impl(AltroSolver& s) : solver(s) { cholmod_start(&common); common.print = 0; }
  ~Impl() { cholmod_finish(&common); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
  // Triplets of D (row, column, value) and the right-hand side d.
  std::vector<int> ti, tj;
  std::vector<double> tx, rhs, metric;
};

ActiveSetProjection::ActiveSetProjection(AltroSolver& solver) : impl_(std::make_unique<Impl>(solver)) {}
ActiveSetProjection::~ActiveSetProjection() = default;

ProjectionResult ActiveSetProjection::project(double tolerance, int max_iterations) {
  AltroSolver& s = impl_->solver;
  Impl& m = *impl_;
  ProjectionResult out;
  if (s.ns_ > 0) {
    out.message = "the iterate still has slack inputs";
    return out;
  }
  const int n = s.n_, ndx = s.ndx_, nu = s.nu_, nx = s.nx_;
  const int block = nu + ndx;
  const int ny = n * block;
  auto offset_u = [&](int k) { return k * block; };
  auto offset_x = [&](int k) { return k * block - ndx; };  // k >= 1
  Eigen::VectorXd phi(nx), defect(ndx), dx(ndx);
  Eigen::MatrixXd fx(nx, nx), fu(nx, nu), tmp(nx, ndx), a(ndx, ndx), b(ndx, nu);
  Eigen::MatrixXd h(ndx + nu, ndx + nu);
  Eigen::VectorXd g(ndx + nu);
  auto c_max = [&]() {
    s.refresh_constraints(s.x_, s.w_);
    return std::max(s.constraint_violation(), s.max_defect());
  };
  double c = c_max();
  for (int it = 0; it < max_iterations; ++it) {
    out.c_max = c;
    if (c <= tolerance) {
      out.ok = true;
      return out;
    }
    ++out.iterations;
    // The metric: the diagonal of the Gauss-Newton cost Hessian, floored.
    m.metric.assign(idx(ny), 0.0);
    double hmax = 0.0;
    for (int k = 0; k <= n; ++k) {
      s.cost_expansion(k, s.x_.col(k), s.w_.col(k), h, g);
      if (k >= 1)
        for (int j = 0; j < ndx; ++j) m.metric[idx(offset_x(k) + j)] = h(j, j);
      if (k < n)
        for (int j = 0; j < nu; ++j) m.metric[idx(offset_u(k) + j)] = h(ndx + j, ndx + j);
    }
    for (const double v : m.metric) hmax = std::max(hmax, v);
    const double floor = std::max(kMetricFloor * hmax, 1e-12);
    for (double& v : m.metric) v = 1.0 / std::sqrt(std::max(v, floor));  // H^-1/2
    // Active bounds and goal components fix their variable at the bound: the
    // column leaves the system (metric 0) instead of adding a row, so that a state
    // bound reached by a chain of saturated inputs gives an empty row rather than
    // a linearly dependent one.
    for (int k = 0; k <= n; ++k) {
      AltroSolver::Stage& st = s.stages_[idx(k)];
      const auto& list = s.boxes(k);
      for (std::size_t i = 0; i < list.size(); ++i) {
        const auto& bx = list[i];
        const auto ii = static_cast<Eigen::Index>(i);
        if (!(bx.equality || st.c_box[ii] > 0.0 || st.lam_box[ii] > 0.0)) continue;
        const int col = bx.z < ndx ? offset_x(k) + bx.z : offset_u(k) + (bx.z - ndx);
        m.metric[idx(col)] = 0.0;
        if (bx.var < nx) {
          s.x_(bx.var, k) = bx.bound;
        } else {
          s.w_(bx.var - nx, k) = bx.bound;
        }
      }
    }
    s.refresh_constraints(s.x_, s.w_);
    // Rows: dynamics A dx_k + B du_k - dx_{k+1} = -b_k, then the active constraint rows.
    m.ti.clear();
    m.tj.clear();
    m.tx.clear();
    m.rhs.clear();
    int row = 0;
    auto add = [&](int r, int col, double v) {
      if (v == 0.0 || m.metric[idx(col)] == 0.0) return;
      m.ti.push_back(r);
      m.tj.push_back(col);
      m.tx.push_back(v * m.metric[idx(col)]);
    };
    for (int k = 0; k < n; ++k) {
      const auto xk = s.x_.col(k);
      const auto x1 = s.x_.col(k + 1);
      s.rk4_.step_with_sensitivities(xk, s.w_.col(k).head(nu), s.ocp_.parameters(), s.ocp_.time_steps()[idx(k)], phi,
                                     fx, fu);
      s.tangent_.minus(phi, x1, defect);
      s.tangent_.right_basis(fx, xk, tmp);
      s.tangent_.left_pseudo_inverse(tmp, x1, a);
      s.tangent_.left_pseudo_inverse(fu, x1, b);
      for (int i = 0; i < ndx; ++i) {
        if (k >= 1)
          for (int j = 0; j < ndx; ++j) add(row + i, offset_x(k) + j, a(i, j));
        for (int j = 0; j < nu; ++j) add(row + i, offset_u(k) + j, b(i, j));
        add(row + i, offset_x(k + 1) + i, -1.0);
        m.rhs.push_back(defect[i]);
      }
      row += ndx;
    }
    for (int k = 0; k <= n; ++k) {
      AltroSolver::Stage& st = s.stages_[idx(k)];
      const int rows = s.general_rows(k);
      if (rows == 0) continue;
      s.general_constraints(k, s.x_.col(k), s.w_.col(k), st.c_gen, &st.jac_gen);
      for (int i = 0; i < rows; ++i) {
        if (!(s.general_equality(k, i) || st.c_gen[i] > 0.0 || st.lam_gen[i] > 0.0)) continue;
        for (int j = 0; j < ndx; ++j) add(row, offset_x(k) + j, st.jac_gen(i, j));
        if (k < n)
          for (int j = 0; j < nu; ++j) add(row, offset_u(k) + j, st.jac_gen(i, ndx + j));
        m.rhs.push_back(st.c_gen[i]);
        ++row;
      }
    }
    // CHOLMOD: M (row x ny), L L^T = M M^T + beta I.
    cholmod_common* cc = &m.common;
    cholmod_triplet* t = cholmod_allocate_triplet(static_cast<std::size_t>(row), static_cast<std::size_t>(ny),
                                                  m.tx.size(), 0, CHOLMOD_REAL, cc);
    if (t == nullptr) {
      out.message = "CHOLMOD could not allocate the triplet matrix";
      return out;
    }
    std::copy(m.ti.begin(), m.ti.end(), static_cast<int*>(t->i));
    std::copy(m.tj.begin(), m.tj.end(), static_cast<int*>(t->j));
    std::copy(m.tx.begin(), m.tx.end(), static_cast<double*>(t->x));
    t->nnz = m.tx.size();
    cholmod_sparse* mat = cholmod_triplet_to_sparse(t, m.tx.size(), cc);
    cholmod_free_triplet(&t, cc);
    cholmod_factor* l = mat ? cholmod_analyze(mat, cc) : nullptr;
    double beta[2] = {std::getenv("ALTRO_BETA") ? std::atof(std::getenv("ALTRO_BETA")) : kBeta, 0.0};
    bool factored = l != nullptr && cholmod_factorize_p(mat, beta, nullptr, 0, l, cc) != 0 &&
                    cc->status == CHOLMOD_OK;
    cholmod_dense* nu_vec = nullptr;
    cholmod_dense* dy = nullptr;
    if (factored) {
      cholmod_dense* r = cholmod_allocate_dense(static_cast<std::size_t>(row), 1, static_cast<std::size_t>(row),
                                                CHOLMOD_REAL, cc);
      std::copy(m.rhs.begin(), m.rhs.end(), static_cast<double*>(r->x));
      nu_vec = cholmod_solve(CHOLMOD_A, l, r, cc);
      cholmod_free_dense(&r, cc);
      dy = cholmod_zeros(static_cast<std::size_t>(ny), 1, CHOLMOD_REAL, cc);
      double one[2] = {1.0, 0.0}, zero[2] = {0.0, 0.0};
      factored = nu_vec != nullptr && dy != nullptr && cholmod_sdmult(mat, 1, one, zero, nu_vec, dy, cc) != 0;
    }
    Eigen::VectorXd step = Eigen::VectorXd::Zero(ny);
    if (factored) {
      const double* v = static_cast<const double*>(dy->x);
      for (int i = 0; i < ny; ++i) step[i] = -v[i] * m.metric[idx(i)];  // dy = -H^-1/2 M^T nu
    }
    cholmod_free_dense(&nu_vec, cc);
    cholmod_free_dense(&dy, cc);
    cholmod_free_factor(&l, cc);
    cholmod_free_sparse(&mat, cc);
    if (!factored || !step.allFinite()) {
      out.message = "the sparse factorization of the active constraints failed";
      return out;
    }
    if (std::getenv("ALTRO_DEBUG")) {
      Eigen::VectorXd lin = Eigen::Map<const Eigen::VectorXd>(m.rhs.data(), row);
      for (std::size_t e = 0; e < m.tx.size(); ++e) lin[m.ti[e]] += m.tx[e] / m.metric[idx(m.tj[e])] * step[m.tj[e]];
      std::fprintf(stderr, "c after clamping %g\n", std::max(s.constraint_violation(), s.max_defect()));
      Eigen::Index at = 0;
      std::fprintf(stderr, "linear residual %g at row %ld (rhs %g), |step| %g\n", lin.cwiseAbs().maxCoeff(&at), static_cast<long>(at), m.rhs[idx(static_cast<int>(at))], step.cwiseAbs().maxCoeff());
    }
    // Backtracking on c_max.
    const Eigen::MatrixXd x_old = s.x_, w_old = s.w_;
    double alpha = 1.0;
    bool improved = false;
    for (int trial = 0; trial < kMaxBacktracks; ++trial, alpha *= 0.5) {
      for (int k = 1; k <= n; ++k) {
        dx = alpha * step.segment(offset_x(k), ndx);
        s.tangent_.plus(x_old.col(k), dx, s.x_.col(k));
      }
      for (int k = 0; k < n; ++k) s.w_.col(k).head(nu) = w_old.col(k).head(nu) + alpha * step.segment(offset_u(k), nu);
      const double c_new = c_max();
      if (std::getenv("ALTRO_DEBUG")) std::fprintf(stderr, "proj it %d rows %d alpha %g c %g -> %g (defect %g)\n", it, row, alpha, c, c_new, s.max_defect());
      if (std::isfinite(c_new) && c_new < c) {
        c = c_new;
        improved = true;
        break;
      }
    }
    if (!improved) {
      s.x_ = x_old;
      s.w_ = w_old;
      s.refresh_constraints(s.x_, s.w_);
      out.c_max = c;
      out.message = "no step reduced c_max (" + core::format_number(c) + ")";
      return out;
    }
  }
  out.c_max = c;
  out.ok = c <= tolerance;
  if (!out.ok) out.message = "c_max " + core::format_number(c) + " after " + std::to_string(out.iterations) + " steps";
  return out;
}

}  // namespace ocplab::backends::altro
