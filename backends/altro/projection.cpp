#include "backends/altro/projection.hpp"

#include <cholmod.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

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

/// The Newton system, kept across projections: the triplets of M = D H^-1/2 (row,
/// column, value), the right-hand side d and H^-1/2 per column of D.
struct SystemBuffers {
  std::vector<int> ti, tj;
  std::vector<double> tx, rhs, metric;
};

/// Solves (M M^T + beta I) nu = rhs and returns dy = -H^-1/2 M^T nu (metric = H^-1/2
/// per column); false if CHOLMOD fails.
bool solve_normal_equations(cholmod_common* cc, int rows, int cols, const SystemBuffers& system, double beta_value,
                            Eigen::VectorXd& step) {
  const std::vector<int>& ti = system.ti;
  const std::vector<int>& tj = system.tj;
  const std::vector<double>& tx = system.tx;
  const std::vector<double>& rhs = system.rhs;
  const std::vector<double>& metric = system.metric;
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

/// One projection of a view's iterate.  y = [u_0, dx_1, u_1, ..., dx_N, dx_0,free]: u_k at
/// k (nu + ndx), dx_k at k (nu + ndx) - ndx, then x_0's free components (AltroProblem::
/// free_initial(), a free-time problem's duration) at N (nu + ndx).
class Projector {
 public:
  Projector(const ProjectionView& view, cholmod_common* cc, SystemBuffers& system);
  ProjectionResult run(double tolerance, int max_iterations);

 private:
  enum class Step { improved, grew, factorization_failed, no_progress };
  [[nodiscard]] int offset_u(int k) const { return k * (nu_ + ndx_); }
  [[nodiscard]] int offset_x(int k) const { return k * (nu_ + ndx_) - ndx_; }  // k >= 1
  [[nodiscard]] int offset_free(std::size_t i) const { return n_ * (nu_ + ndx_) + static_cast<int>(i); }
  /// Adds row `row` of a stage-0 Jacobian over [dx_0; ...] at x_0's free components.
  void add_free_initial(int row, const Eigen::Ref<const Eigen::RowVectorXd>& jacobian_row);
  /// Refreshes the row values at the iterate; the largest violation, defects included.
  double c_max();
  void refresh_values();
  void restore(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w);
  /// H^-1/2 from the diagonal of the Gauss-Newton cost Hessian, floored.
  void compute_metric();
  /// Puts the active box rows' variables on their bounds and out of the system.
  void fix_active_boxes();
  /// Adds v (of column col of D) to the triplets of M, unless the column is fixed.
  void add(int row, int col, double v);
  /// Rows A dx_k + B du_k - dx_{k+1} = -b_k, then the active general rows.
  void add_dynamics_rows();
  void add_general_rows();
  /// Solves and backtracks from the linearization point, raising beta when no step helps.
  Step newton_step(int it, double& c);
  /// Step lengths 1, 1/2, ... of the last solution; whether one reduced c (then c is
  /// its c_max), or grew the active set instead.
  bool backtrack(int it, double& c, bool& grew);
  /// Marks active the inactive rows that the trial point violates and that were near
  /// their boundary (within margin) at the linearization point; returns how many.
  /// Rows far inside that a step violates call for a shorter step instead.
  int activate_violated(double margin);

  StageFunctions& f_;
  const AltroProblem& p_;
  Eigen::MatrixXd& x_;
  Eigen::MatrixXd& w_;
  const bool verbose_;
  const std::vector<RowValues>* shifts_;
  cholmod_common* cc_;
  SystemBuffers& system_;
  std::vector<double>& metric_;  // system_.metric
  const int n_, ndx_, nu_, nx_, ny_;
  int rows_ = 0;            // of the current system
  double beta_ = kBeta;
  // The active set only grows during a projection (violated rows join it), so that
  // a step that violates an inactive row cannot make the iteration cycle.
  std::vector<std::vector<char>> box_active_, gen_active_;
  // Row values at the iterate and at the linearization point, per stage.
  std::vector<RowValues> values_, values_old_;
  std::vector<Eigen::MatrixXd> jac_;  // general rows' Jacobians over [dx; u]
  Eigen::VectorXd defect_, dx_, step_, g_;
  Eigen::MatrixXd a_, b_, h_, x_old_, w_old_;
};

Projector::Projector(const ProjectionView& view, cholmod_common* cc, SystemBuffers& system)
    : f_(view.functions),
      p_(view.functions.problem()),
      x_(view.x),
      w_(view.w),
      verbose_(view.verbose),
      shifts_(view.shifts),
      cc_(cc),
      system_(system),
      metric_(system.metric),
      n_(p_.horizon()),
      ndx_(p_.ndx()),
      nu_(p_.nu()),
      nx_(p_.nx()),
      ny_(p_.horizon() * (p_.nu() + p_.ndx()) + static_cast<int>(p_.free_initial().size())),
      defect_(ndx_),
      dx_(ndx_),
      step_(ny_),
      g_(ndx_ + nu_),
      a_(ndx_, ndx_),
      b_(ndx_, nu_),
      h_(ndx_ + nu_, ndx_ + nu_) {
  box_active_.resize(idx(n_ + 1));
  gen_active_.resize(idx(n_ + 1));
  values_.resize(idx(n_ + 1));
  jac_.resize(idx(n_ + 1));
  for (int k = 0; k <= n_; ++k) {
    const int general = p_.general_rows(k);
    box_active_[idx(k)].assign(p_.boxes(k).size(), 0);
    gen_active_[idx(k)].assign(idx(general), 0);
    values_[idx(k)].box = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(p_.boxes(k).size()));
    values_[idx(k)].gen = Eigen::VectorXd::Zero(general);
    jac_[idx(k)] = Eigen::MatrixXd::Zero(general, ndx_ + nu_);
  }
  values_old_ = values_;
}

void Projector::refresh_values() {
  for (int k = 0; k <= n_; ++k) {
    f_.row_values(k, x_.col(k), w_.col(k), values_[idx(k)]);
    if (shifts_ != nullptr) {
      values_[idx(k)].box -= (*shifts_)[idx(k)].box;
      values_[idx(k)].gen -= (*shifts_)[idx(k)].gen;
    }
  }
}

double Projector::c_max() {
  refresh_values();
  double v = 0.0;
  for (int k = 0; k <= n_; ++k) v = std::max(v, f_.max_violation(k, values_[idx(k)]));
  if (!std::isfinite(v)) v = std::numeric_limits<double>::infinity();
  return std::max(v, f_.max_defect(x_, w_));
}

void Projector::restore(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w) {
  x_ = x;
  w_ = w;
  refresh_values();
}

ProjectionResult Projector::run(double tolerance, int max_iterations) {
  ProjectionResult out;
  double c = c_max();
  const double c_start = c;
  const Eigen::MatrixXd x_start = x_, w_start = w_;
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
      restore(x_start, w_start);
      return out;
    }
    ++out.iterations;
    compute_metric();
    fix_active_boxes();
    refresh_values();
    system_.ti.clear();
    system_.tj.clear();
    system_.tx.clear();
    system_.rhs.clear();
    rows_ = 0;
    add_dynamics_rows();
    add_general_rows();
    const Step s = newton_step(it, c);
    if (s == Step::factorization_failed) {
      out.message = "the sparse factorization of the active constraints failed";
      return out;
    }
    if (s == Step::no_progress) {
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

void Projector::compute_metric() {
  metric_.assign(idx(ny_), 0.0);
  double hmax = 0.0;
  const std::vector<FreeInitialComponent>& free = p_.free_initial();
  for (int k = 0; k <= n_; ++k) {
    f_.cost_expansion(k, x_.col(k), w_.col(k), h_, g_);
    if (k >= 1)
      for (int j = 0; j < ndx_; ++j) metric_[idx(offset_x(k) + j)] = h_(j, j);
    if (k < n_)
      for (int j = 0; j < nu_; ++j) metric_[idx(offset_u(k) + j)] = h_(ndx_ + j, ndx_ + j);
    // x_0's free component: its largest cost curvature on any stage (the duration's at x_N).
    for (std::size_t i = 0; i < free.size(); ++i)
      metric_[idx(offset_free(i))] = std::max(metric_[idx(offset_free(i))], h_(free[i].z, free[i].z));
  }
  for (const double v : metric_) hmax = std::max(hmax, v);
  const double floor = std::max(kMetricFloor * hmax, 1e-12);
  for (double& v : metric_) v = 1.0 / std::sqrt(std::max(v, floor));  // H^-1/2
}

void Projector::fix_active_boxes() {
  // Active bounds and goal components fix their variable at the bound: the
  // column leaves the system (metric 0) instead of adding a row, so that a state
  // bound reached by a chain of saturated inputs gives an empty row rather than
  // a linearly dependent one.
  for (int k = 0; k <= n_; ++k) {
    const std::vector<BoxRow>& list = p_.boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const BoxRow& bx = list[i];
      char& active = box_active_[idx(k)][i];
      active = active || bx.equality || values_[idx(k)].box[static_cast<Eigen::Index>(i)] >= 0.0;
      if (!active) continue;
      const int col = bx.z < ndx_ ? offset_x(k) + bx.z : offset_u(k) + (bx.z - ndx_);
      metric_[idx(col)] = 0.0;
      // sign (v - bound) - shift = 0.
      const double at = shifts_ == nullptr ? bx.bound
                                           : bx.bound + bx.sign * (*shifts_)[idx(k)].box[static_cast<Eigen::Index>(i)];
      if (bx.var < nx_) {
        x_(bx.var, k) = at;
      } else {
        w_(bx.var - nx_, k) = at;
      }
    }
  }
}

void Projector::add(int row, int col, double v) {
  if (v == 0.0 || metric_[idx(col)] == 0.0) return;
  system_.ti.push_back(row);
  system_.tj.push_back(col);
  system_.tx.push_back(v * metric_[idx(col)]);
}

void Projector::add_free_initial(int row, const Eigen::Ref<const Eigen::RowVectorXd>& jacobian_row) {
  const std::vector<FreeInitialComponent>& free = p_.free_initial();
  for (std::size_t i = 0; i < free.size(); ++i) add(row, offset_free(i), jacobian_row[free[i].z]);
}

void Projector::add_dynamics_rows() {
  for (int k = 0; k < n_; ++k) {
    const auto xk = x_.col(k);
    const auto x1 = x_.col(k + 1);
    p_.tangent().minus(f_.step_with_jacobians(k, xk, w_.col(k).head(nu_)), x1, defect_);
    f_.tangent_jacobians(x1, a_, b_);
    for (int i = 0; i < ndx_; ++i) {
      if (k >= 1)
        for (int j = 0; j < ndx_; ++j) add(rows_ + i, offset_x(k) + j, a_(i, j));
      if (k == 0) add_free_initial(rows_ + i, a_.row(i));
      for (int j = 0; j < nu_; ++j) add(rows_ + i, offset_u(k) + j, b_(i, j));
      add(rows_ + i, offset_x(k + 1) + i, -1.0);
      system_.rhs.push_back(defect_[i]);
    }
    rows_ += ndx_;
  }
}

void Projector::add_general_rows() {
  for (int k = 0; k <= n_; ++k) {
    const int general = p_.general_rows(k);
    if (general == 0) continue;
    Eigen::VectorXd& c = values_[idx(k)].gen;
    const Eigen::MatrixXd& jac = jac_[idx(k)];
    f_.general_constraints(k, x_.col(k), w_.col(k), c, &jac_[idx(k)]);
    if (shifts_ != nullptr) c -= (*shifts_)[idx(k)].gen;
    for (int i = 0; i < general; ++i) {
      char& active = gen_active_[idx(k)][idx(i)];
      active = active || p_.general_equality(k, i) || c[i] > 0.0;
      if (!active) continue;
      if (k >= 1)
        for (int j = 0; j < ndx_; ++j) add(rows_, offset_x(k) + j, jac(i, j));
      if (k == 0) add_free_initial(rows_, jac.row(i).head(ndx_));
      if (k < n_)
        for (int j = 0; j < nu_; ++j) add(rows_, offset_u(k) + j, jac(i, ndx_ + j));
      system_.rhs.push_back(c[i]);
      ++rows_;
    }
  }
}

Projector::Step Projector::newton_step(int it, double& c) {
  // Newton step with backtracking on c_max; a step that does not help is retried
  // with a larger diagonal shift (Levenberg-Marquardt on the active constraints),
  // which tames nearly dependent rows.
  x_old_ = x_;
  w_old_ = w_;
  values_old_ = values_;
  bool improved = false, grew = false;
  for (; beta_ <= kMaxBeta && !improved; beta_ *= 100.0) {
    if (!solve_normal_equations(cc_, rows_, ny_, system_, beta_, step_)) {
      restore(x_old_, w_old_);
      return Step::factorization_failed;
    }
    improved = backtrack(it, c, grew);
    if (improved || grew) break;
  }
  if (grew) {
    // The full step violates rows outside the active set: they are in now;
    // linearize again from the old point.
    x_ = x_old_;
    w_ = w_old_;
    c = c_max();
    return Step::grew;
  }
  if (!improved) {
    restore(x_old_, w_old_);
    return Step::no_progress;
  }
  beta_ = std::max(kBeta, beta_ / 100.0);
  return Step::improved;
}

bool Projector::backtrack(int it, double& c, bool& grew) {
  double alpha = 1.0;
  for (int trial = 0; trial < kMaxBacktracks; ++trial, alpha *= 0.5) {
    for (int k = 1; k <= n_; ++k) {
      dx_ = alpha * step_.segment(offset_x(k), ndx_);
      p_.tangent().plus(x_old_.col(k), dx_, x_.col(k));
    }
    for (int k = 0; k < n_; ++k) w_.col(k).head(nu_) = w_old_.col(k).head(nu_) + alpha * step_.segment(offset_u(k), nu_);
    const std::vector<FreeInitialComponent>& free = p_.free_initial();
    for (std::size_t i = 0; i < free.size(); ++i) {
      const FreeInitialComponent& fi = free[i];
      x_(fi.var, 0) = std::clamp(x_old_(fi.var, 0) + alpha * step_[offset_free(i)], fi.lower, fi.upper);
    }
    const double c_new = c_max();
    if (verbose_)
      std::printf("projection %2d  rows %6d  beta %.0e  alpha %.3g  c_max %.3e -> %.3e\n", it, rows_, beta_, alpha, c,
                  c_new);
    if (std::isfinite(c_new) && c_new < c) {
      c = c_new;
      return true;
    }
    if (trial == 0 && std::isfinite(c_new) && activate_violated(10.0 * c) > 0) {
      grew = true;
      return false;
    }
  }
  return false;
}

int Projector::activate_violated(double margin) {
  int added = 0;
  for (int k = 0; k <= n_; ++k) {
    const RowValues& now = values_[idx(k)];
    const RowValues& old = values_old_[idx(k)];
    for (std::size_t i = 0; i < p_.boxes(k).size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      if (box_active_[idx(k)][i] || now.box[ii] < 0.0 || old.box[ii] < -margin) continue;
      box_active_[idx(k)][i] = 1;
      ++added;
    }
    for (int i = 0; i < p_.general_rows(k); ++i) {
      if (gen_active_[idx(k)][idx(i)] || now.gen[i] <= 0.0 || old.gen[i] < -margin) continue;
      gen_active_[idx(k)][idx(i)] = 1;
      ++added;
    }
  }
  return added;
}

}  // namespace

struct ActiveSetProjection::Impl {
  cholmod_common common{};
  SystemBuffers system;
  Impl() {
    cholmod_start(&common);
    common.print = 0;
  }
  ~Impl() { cholmod_finish(&common); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;
};

ActiveSetProjection::ActiveSetProjection() : impl_(std::make_unique<Impl>()) {}
ActiveSetProjection::~ActiveSetProjection() = default;

ProjectionResult ActiveSetProjection::project(const ProjectionView& view, double tolerance, int max_iterations) {
  if (view.w.rows() != view.functions.problem().nu()) {
    ProjectionResult out;
    out.message = "the iterate still has slack inputs";
    return out;
  }
  Projector projector(view, &impl_->common, impl_->system);
  return projector.run(tolerance, max_iterations);
}

}  // namespace ocplab::backends::altro
