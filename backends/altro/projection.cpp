#include "backends/altro/projection.hpp"

#include <cholmod.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "backends/altro/altro_solver.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::altro {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }
constexpr double kBeta = 1e-10;    // diagonal shift of M M^T (rank-deficient active sets)
constexpr double kMaxBeta = 1e-3;  // largest shift tried
constexpr double kMetricFloor = 1e-6;     // H >= floor * max diag(H)
constexpr int kMaxBacktracks = 8;
constexpr int kSlowSteps = 6;        // a projection that has not reduced c_max to
constexpr double kSlowRatio = 0.3;   // this fraction after that many steps gives up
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

namespace {

/// Solves (M M^T + beta I) nu = rhs and returns dy = -H^-1/2 M^T nu (metric = H^-1/2
/// per column); false if CHOLMOD fails.
bool solve_normal_equations(cholmod_common* cc, int rows, int cols, const std::vector<int>& ti,
                            const std::vector<int>& tj, const std::vector<double>& tx, const std::vector<double>& rhs,
                            const std::vector<double>& metric, double beta_value, Eigen::VectorXd& step) {
  cholmod_triplet* t = cholmod_allocate_triplet(static_cast<std::size_t>(rows), static_cast<std::size_t>(cols),
                                                tx.size(), 0, CHOLMOD_REAL, cc);
  if (t == nullptr) return false;
  std::copy(ti.begin(), ti.end(), static_cast<int*>(t->i));
  std::copy(tj.begin(), tj.end(), static_cast<int*>(t->j));
  std::copy(tx.begin(), tx.end(), static_cast<double*>(t->x));
  t->nnz = tx.size();
  cholmod_sparse* mat = cholmod_triplet_to_sparse(t, tx.size(), cc);
  cholmod_free_triplet(&t, cc);
  cholmod_factor* l = mat ? cholmod_analyze(mat, cc) : nullptr;  // orders M M^T
  double beta[2] = {beta_value, 0.0};
  bool ok = l != nullptr && cholmod_factorize_p(mat, beta, nullptr, 0, l, cc) != 0 && cc->status == CHOLMOD_OK;
  cholmod_dense* nu = nullptr;
  cholmod_dense* dy = nullptr;
  if (ok) {
    cholmod_dense* r =
        cholmod_allocate_dense(static_cast<std::size_t>(rows), 1, static_cast<std::size_t>(rows), CHOLMOD_REAL, cc);
    ok = r != nullptr;
    if (ok) {
      std::copy(rhs.begin(), rhs.end(), static_cast<double*>(r->x));
      nu = cholmod_solve(CHOLMOD_A, l, r, cc);
      cholmod_free_dense(&r, cc);
      dy = cholmod_zeros(static_cast<std::size_t>(cols), 1, CHOLMOD_REAL, cc);
      double one[2] = {1.0, 0.0}, zero[2] = {0.0, 0.0};
      ok = nu != nullptr && dy != nullptr && cholmod_sdmult(mat, 1, one, zero, nu, dy, cc) != 0;
    }
  }
  if (ok) {
    const double* v = static_cast<const double*>(dy->x);
    for (int i = 0; i < cols; ++i) step[i] = -v[i] * metric[idx(i)];
  }
  cholmod_free_dense(&nu, cc);
  cholmod_free_dense(&dy, cc);
  cholmod_free_factor(&l, cc);
  cholmod_free_sparse(&mat, cc);
  return ok && step.allFinite();
}

}  // namespace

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
  Eigen::VectorXd phi(nx), defect(ndx), dx(ndx), step(ny);
  Eigen::MatrixXd fx(nx, nx), fu(nx, nu), tmp(nx, ndx), a(ndx, ndx), b(ndx, nu);
  Eigen::MatrixXd h(ndx + nu, ndx + nu);
  Eigen::VectorXd g(ndx + nu);
  auto c_max = [&]() {
    s.refresh_constraints(s.x_, s.w_);
    return std::max(s.constraint_violation(), s.max_defect());
  };
  // The active set only grows during a projection (violated rows join it), so that
  // a step that violates an inactive row cannot make the iteration cycle.
  std::vector<std::vector<char>> box_active(idx(n + 1)), gen_active(idx(n + 1));
  for (int k = 0; k <= n; ++k) {
    box_active[idx(k)].assign(s.boxes(k).size(), 0);
    gen_active[idx(k)].assign(idx(s.general_rows(k)), 0);
  }
  // Constraint values at the linearization point, per stage.
  std::vector<Eigen::VectorXd> c_box_old(idx(n + 1)), c_gen_old(idx(n + 1));
  // Marks active the inactive rows that the trial point violates and that were
  // near their boundary (within margin) at the linearization point; returns how
  // many.  Rows far inside that a step violates call for a shorter step instead.
  auto activate_violated = [&](double margin) {
    int added = 0;
    for (int k = 0; k <= n; ++k) {
      const AltroSolver::Stage& st = s.stages_[idx(k)];
      for (std::size_t i = 0; i < s.boxes(k).size(); ++i) {
        const auto ii = static_cast<Eigen::Index>(i);
        if (box_active[idx(k)][i] || st.c_box[ii] < 0.0 || c_box_old[idx(k)][ii] < -margin) continue;
        box_active[idx(k)][i] = 1;
        ++added;
      }
      for (int i = 0; i < s.general_rows(k); ++i) {
        if (gen_active[idx(k)][idx(i)] || st.c_gen[i] <= 0.0 || c_gen_old[idx(k)][i] < -margin) continue;
        gen_active[idx(k)][idx(i)] = 1;
        ++added;
      }
    }
    return added;
  };
  double c = c_max();
  double beta = kBeta;
  const double c_start = c;
  const Eigen::MatrixXd x_start = s.x_, w_start = s.w_;
  for (int it = 0; it < max_iterations; ++it) {
    out.c_max = c;
    if (c <= tolerance) {
      out.ok = true;
      return out;
    }
    if (it >= kSlowSteps && c > kSlowRatio * c_start) {
      // Newton on a regular active set gains orders of magnitude per step; this
      // one is degenerate, and AL iterations are the better use of the time.
      out.message = "c_max " + core::format_number(c) + " after " + std::to_string(out.iterations) +
                    " steps (slow: degenerate active set)";
      s.x_ = x_start;
      s.w_ = w_start;
      s.refresh_constraints(s.x_, s.w_);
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
        char& active = box_active[idx(k)][i];
        active = active || bx.equality || st.c_box[static_cast<Eigen::Index>(i)] >= 0.0;
        if (!active) continue;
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
    // Rows: dynamics A dx_k + B du_k - dx_{k+1} = -b_k, then the active general rows.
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
        char& active = gen_active[idx(k)][idx(i)];
        active = active || s.general_equality(k, i) || st.c_gen[i] > 0.0;
        if (!active) continue;
        for (int j = 0; j < ndx; ++j) add(row, offset_x(k) + j, st.jac_gen(i, j));
        if (k < n)
          for (int j = 0; j < nu; ++j) add(row, offset_u(k) + j, st.jac_gen(i, ndx + j));
        m.rhs.push_back(st.c_gen[i]);
        ++row;
      }
    }
    // Newton step with backtracking on c_max; a step that does not help is retried
    // with a larger diagonal shift (Levenberg-Marquardt on the active constraints),
    // which tames nearly dependent rows.
    const Eigen::MatrixXd x_old = s.x_, w_old = s.w_;
    for (int k = 0; k <= n; ++k) {
      c_box_old[idx(k)] = s.stages_[idx(k)].c_box;
      c_gen_old[idx(k)] = s.stages_[idx(k)].c_gen;
    }
    bool improved = false, grew = false;
    for (; beta <= kMaxBeta && !improved; beta *= 100.0) {
      if (!solve_normal_equations(&m.common, row, ny, m.ti, m.tj, m.tx, m.rhs, m.metric, beta, step)) {
        out.message = "the sparse factorization of the active constraints failed";
        s.x_ = x_old;
        s.w_ = w_old;
        s.refresh_constraints(s.x_, s.w_);
        return out;
      }
      double alpha = 1.0;
      for (int trial = 0; trial < kMaxBacktracks; ++trial, alpha *= 0.5) {
        for (int k = 1; k <= n; ++k) {
          dx = alpha * step.segment(offset_x(k), ndx);
          s.tangent_.plus(x_old.col(k), dx, s.x_.col(k));
        }
        for (int k = 0; k < n; ++k)
          s.w_.col(k).head(nu) = w_old.col(k).head(nu) + alpha * step.segment(offset_u(k), nu);
        const double c_new = c_max();
        if (s.options_.verbose)
          std::printf("projection %2d  rows %6d  beta %.0e  alpha %.3g  c_max %.3e -> %.3e\n", it, row, beta, alpha,
                      c, c_new);
        if (std::isfinite(c_new) && c_new < c) {
          c = c_new;
          improved = true;
          break;
        }
        if (trial == 0 && std::isfinite(c_new) && activate_violated(10.0 * c) > 0) {
          // The full step violates rows outside the active set: take them in and
          // linearize again from the old point.
          grew = true;
          break;
        }
      }
      if (improved || grew) break;
    }
    if (grew) {
      s.x_ = x_old;
      s.w_ = w_old;
      c = c_max();
      continue;
    }
    if (improved) {
      beta = std::max(kBeta, beta / 100.0);
    } else {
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
