#include "backends/rti/rti_sqp.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "backends/qp/condensed_qp.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "core/dense_kernels.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::rti {
namespace {

std::size_t idx(int k) { return static_cast<std::size_t>(k); }
constexpr double kActiveMultiplier = 1e-7;  // a multiplier above this marks its constraint active
constexpr double kVerifyTolerance = 1e-9;   // primal and dual feasibility of the predicted solution
constexpr double kActiveSlack = 1e-7;       // a soft row's slack above this marks its side violated

}  // namespace

struct RtiSqp::Term {
  const core::CostTerm* cost = nullptr;
  Eigen::VectorXd r, wr;
  Eigen::MatrixXd jx, ju, wjx, wju;
};

const char* to_string(ControlSource source) {
  switch (source) {
    case ControlSource::optimal: return "optimal";
    case ControlSource::shifted_previous: return "shifted_previous";
    case ControlSource::safe_fallback: return "safe_fallback";
    case ControlSource::relaxed: return "relaxed";
  }
  return "?";
}

const core::OptionTable<RtiOptions>& rti_option_table() {
  using T = core::OptionTable<RtiOptions>;
  using R = core::RealRange;
  static const T table(
      "backend rti",
      {T::choice("qp_solver", &RtiOptions::qp_solver, {"structured", "condensed"},
                 "QP solver: the Riccati interior point method or the condensed dense baseline"),
       T::integer("max_iter", &RtiOptions::sqp_max_iterations, 1, 1000000000, "SQP iterations of a full solve"),
       T::real("tol", &RtiOptions::sqp_tolerance, R::positive(), "SQP stop: step and constraint violation (inf-norm)"),
       T::real("levenberg", &RtiOptions::levenberg, R::nonnegative(), "added to the Gauss-Newton Hessian's diagonal"),
       T::integer("substeps", [](auto& o) -> auto& { return o.rk4.substeps; }, 1, 1000000000, "RK4 steps per interval"),
       T::real("qp_tol", [](auto& o) -> auto& { return o.qp.tolerance; }, R::positive(),
               "QP residual tolerance (absolute, inf-norm; floored at 1e-12 of the gradients, qp::kkt_scale)"),
       T::integer("qp_max_iter", [](auto& o) -> auto& { return o.qp.max_iterations; }, 1, 1000000000,
                  "interior point iterations per QP"),
       T::flag("predict_active_set", &RtiOptions::predict_active_set,
               "feedback by one Riccati sweep on the predicted active set (structured only)"),
       T::integer("max_active_set_iterations", &RtiOptions::max_active_set_iterations, 1, 1000000000,
                  "active-set corrections before the interior point fallback"),
       T::flag("seed_active_set", &RtiOptions::seed_active_set,
               "a failed prediction is replaced, in the preparation, by the active set of the interior point "
               "solution at the predicted state"),
       T::integer("seed_active_set_iterations", &RtiOptions::seed_active_set_iterations, 1, 1000000000,
                  "active-set corrections in the preparation after the seed, before giving up the fast path"),
       T::flag("warm_start_qp", &RtiOptions::warm_start_qp,
               "the feedback's interior point fallback starts from the preparation's solution"),
       T::real("fast_path_kkt_tolerance", &RtiOptions::fast_path_kkt_tolerance, R::positive(),
               "KKT residual the fast path must reach, relative to the gradients (qp::kkt_scale); else the interior point method solves"),
       T::real("feedback_deadline_s", &RtiOptions::feedback_deadline_s, R::nonnegative(),
               "feedback deadline [s] (0 = none)"),
       T::real("armijo", &RtiOptions::armijo, R::open(0.0, 0.5), "line search sufficient decrease"),
       T::integer("max_line_search", &RtiOptions::max_line_search, 1, 1000000000, "line search halvings")});
  return table;
}

bool RtiOptions::is_valid(std::string* error) const {
  if (!rti_option_table().is_valid(*this, error)) return false;
  std::string sub;
  const auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!qp.is_valid(&sub)) return fail("qp." + sub);
  if (!rk4.is_valid(&sub)) return fail("rk4." + sub);
  return true;
}

std::string RtiSqp::unsupported(const core::Ocp& ocp) {
  if (ocp.has_goal())
    return "terminal goal constraints are not supported by rti (the NMPC formulation uses terminal costs)";
  const core::TangentSpace t(ocp.model());
  for (int i = 0; i < ocp.nx(); ++i) {
    if (t.is_quaternion_component(i) && (std::isfinite(ocp.state_lower()[i]) || std::isfinite(ocp.state_upper()[i])))
      return "bounds on quaternion component " + ocp.model().state_names()[idx(i)] + " are not supported by rti";
  }
  return "";
}

RtiSqp::RtiSqp(const core::Ocp& ocp, const RtiOptions& options)
    : ocp_(ocp),
      options_(options),
      tangent_(ocp.model()),
      rk4_(ocp.model(), options.rk4),
      n_(ocp.horizon()),
      nx_(ocp.nx()),
      ndx_(tangent_.ndx()),
      nu_(ocp.nu()) {
  std::string error;
  if (!options.is_valid(&error)) throw core::ValidationError("rti", error);
  if (const std::string why = unsupported(ocp); !why.empty()) throw core::ValidationError("rti", why);
  path_rows_.assign(idx(n_ + 1), 0);
  for (int k = 0; k <= n_; ++k)
    for (const core::PathConstraint& c : ocp.path_constraints())
      if (c.stages.contains(k, n_)) path_rows_[idx(k)] += c.function->size();
  qp::OcpQpDims dims = qp::OcpQpDims::uniform(n_, ndx_, nu_);
  dims.ng = path_rows_;
  // The tangent rows of the finite state bounds, ascending (soft rows and elastic mode).
  std::vector<int> bounded_x;
  for (int i = 0; i < nx_; ++i) {
    const int j = tangent_.tangent_index(i);
    if (j >= 0 && (std::isfinite(ocp.state_lower()[i]) || std::isfinite(ocp.state_upper()[i]))) bounded_x.push_back(j);
  }
  std::sort(bounded_x.begin(), bounded_x.end());
  // Soft rows (ascending per stage: state bounds, then path rows) and their prices;
  // soft_row_x_/g_ hold each row's entry in idxs, -1 for a hard one.
  std::vector<std::vector<std::pair<int, core::SoftPenalty>>> soft(idx(n_ + 1));
  soft_row_x_.assign(idx(n_ + 1), Eigen::VectorXi::Constant(ndx_, -1));
  soft_row_g_.assign(idx(n_ + 1), Eigen::VectorXi());
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    soft_row_g_[s] = Eigen::VectorXi::Constant(path_rows_[s], -1);
    if (const auto& p = ocp.state_bounds_soft(); p && k > 0) {
      for (const int j : bounded_x) {
        soft_row_x_[s][j] = static_cast<int>(soft[s].size());
        soft[s].emplace_back(j, *p);
      }
    }
    int row = 0;
    for (const core::PathConstraint& c : ocp.path_constraints()) {
      if (!c.stages.contains(k, n_)) continue;
      for (int r = 0; r < c.function->size(); ++r, ++row) {
        if (!c.soft) continue;
        soft_row_g_[s][row] = static_cast<int>(soft[s].size());
        soft[s].emplace_back(ndx_ + (k < n_ ? nu_ : 0) + row, *c.soft);
      }
    }
  }
  if (ocp.has_soft_constraints()) {
    dims.ns.clear();
    for (const auto& list : soft) dims.ns.push_back(static_cast<int>(list.size()));
  }
  qp_.resize(dims);
  for (int k = 0; k <= n_ && !dims.ns.empty(); ++k) {
    const std::size_t s = idx(k);
    for (std::size_t j = 0; j < soft[s].size(); ++j) {
      const auto e = static_cast<Eigen::Index>(j);
      qp_.idxs[s][j] = soft[s][j].first;
      qp_.zl[s][e] = qp_.zu[s][e] = soft[s][j].second.l1;
      qp_.Zl[s][e] = qp_.Zu[s][e] = soft[s][j].second.l2;
    }
  }
  sol_.resize(dims);
  prepared_sol_.resize(dims);
  riccati_.setup(dims);
  const auto make_qp_solver = [&](const qp::OcpQpDims& d) -> std::unique_ptr<qp::QpSolver> {
    std::unique_ptr<qp::QpSolver> solver;
    if (options.qp_solver == "condensed") {
      solver = std::make_unique<qp::CondensedQp>(options.qp);
    } else {
      solver = std::make_unique<qp::StructuredIpm>(options.qp);
    }
    solver->setup(d);
    return solver;
  };
  qp_solver_ = make_qp_solver(dims);
  // Elastic mode's QP: the state-bound rows (k >= 1) with a finite bound and every path row.
  {
    qp::OcpQpDims ed = dims;
    ed.ns.assign(idx(n_ + 1), 0);
    std::vector<std::vector<int>> rows(idx(n_ + 1));
    for (int k = 0; k <= n_; ++k) {
      const std::size_t s = idx(k);
      if (k > 0) rows[s] = bounded_x;
      for (int r = 0; r < path_rows_[s]; ++r) rows[s].push_back(ndx_ + dims.nu[s] + r);
      ed.ns[s] = static_cast<int>(rows[s].size());
    }
    if (std::any_of(ed.ns.begin(), ed.ns.end(), [](int v) { return v > 0; })) {
      elastic_qp_.resize(ed);
      elastic_sol_.resize(ed);
      for (int k = 0; k <= n_; ++k) {
        const std::size_t s = idx(k);
        elastic_qp_.idxs[s] = rows[s];
        for (std::size_t j = 0; j < rows[s].size(); ++j) {
          const auto e = static_cast<Eigen::Index>(j);
          // A row soft in qp_ keeps its price.
          const auto& own = qp_.idxs[s];
          const auto it = std::find(own.begin(), own.end(), rows[s][j]);
          const bool soft = it != own.end();
          const auto o = static_cast<Eigen::Index>(it - own.begin());
          elastic_qp_.zl[s][e] = elastic_qp_.zu[s][e] = soft ? qp_.zl[s][o] : kRelaxedL1;
          elastic_qp_.Zl[s][e] = elastic_qp_.Zu[s][e] = soft ? qp_.Zl[s][o] : kRelaxedL2;
        }
      }
      elastic_solver_ = make_qp_solver(ed);
    }
  }

  auto make_terms = [&](const std::vector<core::CostTerm>& costs, std::vector<std::unique_ptr<Term>>& out) {
    for (const core::CostTerm& c : costs) {
      auto t = std::make_unique<Term>();
      const int m = c.residual->size();
      t->cost = &c;
      t->r = t->wr = Eigen::VectorXd::Zero(m);
      t->jx = t->wjx = Eigen::MatrixXd::Zero(m, nx_);
      t->ju = t->wju = Eigen::MatrixXd::Zero(m, nu_);
      out.push_back(std::move(t));
    }
  };
  make_terms(ocp.stage_costs(), stage_terms_);
  make_terms(ocp.terminal_costs(), terminal_terms_);

  const int max_rows = *std::max_element(path_rows_.begin(), path_rows_.end());
  xs_ = Eigen::MatrixXd::Zero(nx_, n_ + 1);
  us_ = Eigen::MatrixXd::Zero(nu_, n_);
  xs_trial_ = xs_;
  us_trial_ = us_;
  phi_ = xtmp_ = Eigen::VectorXd::Zero(nx_);
  zero_u_ = Eigen::VectorXd::Zero(nu_);
  dx0_ = Eigen::VectorXd::Zero(ndx_);
  fx_ = hxx_ = Eigen::MatrixXd::Zero(nx_, nx_);
  fu_ = Eigen::MatrixXd::Zero(nx_, nu_);
  hux_ = Eigen::MatrixXd::Zero(nu_, nx_);
  huu_ = Eigen::MatrixXd::Zero(nu_, nu_);
  tmp_nx_ndx_ = Eigen::MatrixXd::Zero(nx_, ndx_);
  jcx_ = Eigen::MatrixXd::Zero(max_rows, nx_);
  jcu_ = Eigen::MatrixXd::Zero(max_rows, nu_);
  gc_ = Eigen::VectorXd::Zero(max_rows);
  gx_ = Eigen::VectorXd::Zero(nx_);
  gu_ = Eigen::VectorXd::Zero(nu_);
  active_u_.assign(idx(n_ + 1), Eigen::VectorXi::Zero(nu_));
  active_x_.assign(idx(n_ + 1), Eigen::VectorXi::Zero(ndx_));
  active_g_.resize(idx(n_ + 1));
  // Path rows differ per stage (none at k = 0 by default): one capacity for all,
  // so that shift() copies without reallocating; entries past path_rows_[k] are unused.
  for (int k = 0; k <= n_; ++k) active_g_[idx(k)] = Eigen::VectorXi::Zero(max_rows);
  initialize_from_reference();
}

RtiSqp::~RtiSqp() = default;

void RtiSqp::clear_active_set() {
  for (auto* list : {&active_u_, &active_x_, &active_g_})
    for (auto& a : *list) a.setZero();
}

void RtiSqp::initialize_from_reference() {
  for (int k = 0; k <= n_; ++k) {
    const std::span<const double> d = ocp_.stage_data(k);
    xs_.col(k) = Eigen::Map<const Eigen::VectorXd>(d.data(), nx_);
    if (k < n_) us_.col(k) = Eigen::Map<const Eigen::VectorXd>(d.data() + nx_, nu_);
  }
  // A reference may carry non-unit or zero quaternions: normalize (identity if zero).
  for (const int q : ocp_.model().quaternion_offsets()) {
    for (int k = 0; k <= n_; ++k) {
      auto v = xs_.col(k).segment<4>(q);
      if (v.norm() < 1e-12) v << 1.0, 0.0, 0.0, 0.0;
      v.normalize();
    }
  }
  has_solution_ = false;
  prepared_ = false;
  clear_active_set();
}

void RtiSqp::initialize_from_bounds(const Eigen::VectorXd& x0) {
  if (x0.size() != nx_ || !x0.allFinite())
    throw core::ValidationError("rti.x0", "expected " + std::to_string(nx_) + " finite entries");
  // ACADO: the mean of two finite bounds, the one finite bound, or zero; states by simulation.
  const Eigen::VectorXd& lo = ocp_.input_lower();
  const Eigen::VectorXd& hi = ocp_.input_upper();
  for (int i = 0; i < nu_; ++i) {
    const bool fl = std::isfinite(lo[i]), fh = std::isfinite(hi[i]);
    const double v = fl && fh ? 0.5 * (lo[i] + hi[i]) : (fl ? lo[i] : (fh ? hi[i] : 0.0));
    us_.row(i).setConstant(v);
  }
  xs_.col(0) = x0;
  for (int k = 0; k < n_; ++k) rk4_.step(xs_.col(k), us_.col(k), ocp_.parameters(), ocp_.time_steps()[idx(k)], xs_.col(k + 1));
  has_solution_ = false;
  prepared_ = false;
  clear_active_set();
}

void RtiSqp::initialize(const core::Trajectory& guess) {
  if (guess.x.rows() != nx_ || guess.x.cols() != n_ + 1)
    throw core::ValidationError("rti.guess.x", "expected " + std::to_string(nx_) + " x " + std::to_string(n_ + 1));
  if (guess.u.rows() != nu_ || guess.u.cols() != n_)
    throw core::ValidationError("rti.guess.u", "expected " + std::to_string(nu_) + " x " + std::to_string(n_));
  if (!guess.x.allFinite() || !guess.u.allFinite()) throw core::ValidationError("rti.guess", "non-finite entries");
  xs_ = guess.x;
  us_ = guess.u;
  for (const int q : ocp_.model().quaternion_offsets())
    for (int k = 0; k <= n_; ++k) xs_.col(k).segment<4>(q).normalize();
  has_solution_ = true;
  prepared_ = false;
}

void RtiSqp::shift() {
  for (int k = 0; k < n_; ++k) xs_.col(k) = xs_.col(k + 1);
  for (int k = 0; k + 1 < n_; ++k) us_.col(k) = us_.col(k + 1);
  // The last input repeated, the last state simulated with it.
  rk4_.step(xs_.col(n_ - 1), us_.col(n_ - 1), ocp_.parameters(), ocp_.time_steps()[idx(n_ - 1)], phi_);
  if (phi_.allFinite()) xs_.col(n_) = phi_;
  // The active set moves with the guess; the last input stage repeats its neighbour.
  for (int k = 0; k < n_; ++k) {
    active_u_[idx(k)] = active_u_[idx(k + 1)];
    active_x_[idx(k)] = active_x_[idx(k + 1)];
    active_g_[idx(k)] = active_g_[idx(k + 1)];
  }
  if (n_ >= 2) active_u_[idx(n_ - 1)] = active_u_[idx(n_ - 2)];
  active_u_[idx(n_)].setZero();
  prepared_ = false;
}

bool RtiSqp::linearize() {
  const std::span<const double> p = ocp_.parameters();
  const std::vector<double>& dt = ocp_.time_steps();
  bool finite = true;
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    const auto x = xs_.col(k);
    const bool last = k == n_;
    const Eigen::Ref<const Eigen::VectorXd> u = last ? Eigen::Ref<const Eigen::VectorXd>(zero_u_) : us_.col(k);
    const std::span<const double> data = ocp_.stage_data(k);
    // Gauss-Newton cost: H = 2 sum J^T W J, g = 2 sum J^T W r.
    hxx_.setZero();
    hux_.setZero();
    huu_.setZero();
    gx_.setZero();
    gu_.setZero();
    for (const auto& t : last ? terminal_terms_ : stage_terms_) {
      if (t->cost->residual->accumulate_gauss_newton(x, u, data, t->cost->weights, !last, t->r, hxx_, hux_, huu_, gx_,
                                                     gu_)) {
        if (!core::all_finite(t->r)) finite = false;
        continue;  // written directly by the residual (tracking costs)
      }
      t->cost->residual->jacobian(x, u, data, t->r, t->jx, t->ju);
      const auto w = t->cost->weights.asDiagonal();
      t->wr.noalias() = 2.0 * (w * t->r);
      // A residual of the state alone (tracking) or of the input alone (effort) has
      // an exactly zero Jacobian block: its products would add zeros.
      const bool on_x = !t->jx.isZero(0.0);
      const bool on_u = !last && !t->ju.isZero(0.0);
      if (on_x) {
        t->wjx.noalias() = 2.0 * (w * t->jx);
        hxx_.noalias() += t->jx.transpose() * t->wjx;
        gx_.noalias() += t->jx.transpose() * t->wr;
      }
      if (on_u) {
        t->wju.noalias() = 2.0 * (w * t->ju);
        if (on_x) hux_.noalias() += t->ju.transpose() * t->wjx;
        huu_.noalias() += t->ju.transpose() * t->wju;
        gu_.noalias() += t->ju.transpose() * t->wr;
      }
      if (!core::all_finite(t->r)) finite = false;  // a NaN residual whose Jacobian blocks were skipped
    }
    tangent_.right_basis(hxx_, x, tmp_nx_ndx_);
    tangent_.left_basis_transpose(tmp_nx_ndx_, x, qp_.Q[s]);
    tangent_.left_basis_transpose(gx_, x, qp_.q[s]);
    if (options_.levenberg > 0.0) qp_.Q[s].diagonal().array() += options_.levenberg;
    if (!last) {
      tangent_.right_basis(hux_, x, qp_.S[s]);
      qp_.R[s] = huu_;
      if (options_.levenberg > 0.0) qp_.R[s].diagonal().array() += options_.levenberg;
      qp_.r[s] = gu_;
    }
    finite = finite && core::all_finite(qp_.Q[s]) && core::all_finite(qp_.q[s]);
    // Dynamics in tangent coordinates: A = E+(x_{k+1}) Fx E(x_k), B = E+(x_{k+1}) Fu.
    if (!last) {
      rk4_.step_with_sensitivities(x, u, p, dt[s], phi_, fx_, fu_);
      const auto x1 = xs_.col(k + 1);
      tangent_.minus(phi_, x1, qp_.b[s]);
      tangent_.right_basis(fx_, x, tmp_nx_ndx_);
      tangent_.left_pseudo_inverse(tmp_nx_ndx_, x1, qp_.A[s]);
      tangent_.left_pseudo_inverse(fu_, x1, qp_.B[s]);
      finite = finite && core::all_finite(qp_.A[s]) && core::all_finite(qp_.B[s]) && core::all_finite(qp_.b[s]);
    }
    // Path constraints g(x, u) <= 0, linearized: C dx + D du <= -g.
    const int rows = path_rows_[s];
    if (rows > 0) {
      int row = 0;
      for (const core::PathConstraint& c : ocp_.path_constraints()) {
        if (!c.stages.contains(k, n_)) continue;
        const int m = c.function->size();
        c.function->jacobian(x, u, data, gc_.segment(row, m), jcx_.middleRows(row, m), jcu_.middleRows(row, m));
        row += m;
      }
      tangent_.right_basis(jcx_.topRows(rows), x, qp_.C[s]);
      if (!last) qp_.D[s] = jcu_.topRows(rows);
      qp_.ug[s] = -gc_.head(rows);
      finite = finite && core::all_finite(qp_.C[s]) && core::all_finite(qp_.ug[s]);
    }
  }
  return finite;
}

void RtiSqp::set_bounds() {
  const Eigen::VectorXd& xl = ocp_.state_lower();
  const Eigen::VectorXd& xu = ocp_.state_upper();
  for (int k = 1; k <= n_; ++k) {
    for (int i = 0; i < nx_; ++i) {
      const int j = tangent_.tangent_index(i);
      if (j < 0) continue;
      qp_.lbx[idx(k)][j] = xl[i] - xs_(i, k);
      qp_.ubx[idx(k)][j] = xu[i] - xs_(i, k);
    }
  }
  for (int k = 0; k < n_; ++k) {
    qp_.lbu[idx(k)] = ocp_.input_lower() - us_.col(k);
    qp_.ubu[idx(k)] = ocp_.input_upper() - us_.col(k);
  }
}

bool RtiSqp::factorize_predicted() {
  riccati_.clear();
  auto add = [&](int k, qp::RowKind kind, int i, int a, double lower, double upper, int soft) {
    const double bound = a < 0 ? lower : upper;
    if (a == 0 || !std::isfinite(bound)) return true;
    if (a == -2 || a == 2) {
      // A violated soft side: its exact penalty z t + Z/2 t^2 of the violation t
      // (t = lower - v or v - upper) is smooth here.
      if (soft < 0) return true;  // a hard row cannot be violated: dropped, the checks decide
      const std::size_t s = idx(k);
      const auto e = static_cast<Eigen::Index>(soft);
      const double z = a < 0 ? qp_.zl[s][e] : qp_.zu[s][e];
      const double zz = a < 0 ? qp_.Zl[s][e] : qp_.Zu[s][e];
      return riccati_.add_penalty(k, {kind, i, zz, a < 0 ? -z - zz * bound : z - zz * bound});
    }
    return riccati_.add(k, {kind, i, bound});
  };
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    for (int i = 0; i < qp_.dims.nu[s]; ++i)
      if (!add(k, qp::RowKind::u, i, active_u_[s][i], qp_.lbu[s][i], qp_.ubu[s][i], -1)) return false;
    if (k > 0) {
      for (int j = 0; j < ndx_; ++j)
        if (!add(k, qp::RowKind::x, j, active_x_[s][j], qp_.lbx[s][j], qp_.ubx[s][j], soft_row_x_[s][j])) return false;
    }
    for (int i = 0; i < path_rows_[s]; ++i)
      if (!add(k, qp::RowKind::g, i, active_g_[s][i], qp_.lg[s][i], qp_.ug[s][i], soft_row_g_[s][i])) return false;
  }
  return riccati_.factorize(qp_);
}

RtiSqp::Verdict RtiSqp::verify_fast_solution(bool update) {
  // Dual feasibility of the active rows (their multipliers, at most the price on
  // a soft row), primal feasibility of the inactive ones, a positive violation on
  // the priced soft sides.  With update, wrong guesses are corrected (a
  // primal-dual active-set step) over every stage; without, the first one ends
  // the check.
  Verdict verdict = Verdict::confirmed;
  auto wrong = [&](int& state, int value) {
    verdict = Verdict::changed;
    if (update) state = value;
    return !update;
  };
  const bool dropped = riccati_.dropped_rows() > 0;
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    for (auto* v : {&sol_.lam_lbx[s], &sol_.lam_ubx[s], &sol_.lam_lbu[s], &sol_.lam_ubu[s], &sol_.lam_lg[s],
                    &sol_.lam_ug[s], &sol_.sl[s], &sol_.su[s]})
      v->setZero();
    const int rows = path_rows_[s];
    auto gv = gc_.head(rows);
    if (rows > 0) {
      gv.noalias() = qp_.C[s] * sol_.x[s];
      if (qp_.dims.nu[s] > 0) gv.noalias() += qp_.D[s] * sol_.u[s];
    }
    auto state_of = [&](qp::RowKind kind, int i) -> int& {
      return kind == qp::RowKind::u ? active_u_[s][i] : (kind == qp::RowKind::x ? active_x_[s][i] : active_g_[s][i]);
    };
    auto value_of = [&](qp::RowKind kind, int i) {
      return kind == qp::RowKind::u ? sol_.u[s][i] : (kind == qp::RowKind::x ? sol_.x[s][i] : gc_[i]);
    };
    auto soft_of = [&](qp::RowKind kind, int i) {
      return kind == qp::RowKind::u ? -1 : (kind == qp::RowKind::x ? soft_row_x_[s][i] : soft_row_g_[s][i]);
    };
    auto multipliers = [&](qp::RowKind kind, bool lower) -> Eigen::VectorXd& {
      return kind == qp::RowKind::u   ? (lower ? sol_.lam_lbu[s] : sol_.lam_ubu[s])
             : kind == qp::RowKind::x ? (lower ? sol_.lam_lbx[s] : sol_.lam_ubx[s])
                                      : (lower ? sol_.lam_lg[s] : sol_.lam_ug[s]);
    };
    // Active rows: the multiplier sign (nu multiplies v - bound: lower needs nu <= 0).
    for (int r = 0; r < riccati_.rows(k); ++r) {
      const qp::ActiveRow& row = riccati_.row(k, r);
      int& state = state_of(row.kind, row.index);
      const bool lower = state < 0;
      // A row the factorization dropped holds only if the sweep meets it.
      if (dropped) {
        const double v = value_of(row.kind, row.index);
        if (lower ? v < row.value - kVerifyTolerance : v > row.value + kVerifyTolerance) return Verdict::degenerate;
      }
      const double nu = riccati_.multiplier(k, r);
      const double lam = lower ? -nu : nu;
      if (lam < -kVerifyTolerance) {
        if (wrong(state, 0)) return verdict;
        continue;
      }
      // A soft row priced below its multiplier gives way: a positive slack.
      if (const int e = soft_of(row.kind, row.index); e >= 0) {
        const double price = lower ? qp_.zl[s][e] : qp_.zu[s][e];
        if (lam > price + kVerifyTolerance) {
          if (wrong(state, 2 * state)) return verdict;
          continue;
        }
      }
      multipliers(row.kind, lower)[row.index] = std::max(lam, 0.0);
    }
    // Inactive rows: primal feasibility.  Priced soft sides: a violation >= 0,
    // the multiplier z + Z t and the slack t it implies.
    auto check = [&](qp::RowKind kind, int i, double lo, double hi) {
      int& state = state_of(kind, i);
      if (state == -1 || state == 1) return false;
      const double v = value_of(kind, i);
      if (state == 0) {
        if (v < lo - kVerifyTolerance) return wrong(state, -1);
        if (v > hi + kVerifyTolerance) return wrong(state, 1);
        return false;
      }
      const bool lower = state < 0;
      const int e = soft_of(kind, i);
      const double t = lower ? lo - v : v - hi;
      if (e < 0 || t < -kVerifyTolerance) return wrong(state, state / 2);  // back on its bound
      const double slack = std::max(t, 0.0);
      const double lam = lower ? qp_.zl[s][e] + qp_.Zl[s][e] * slack : qp_.zu[s][e] + qp_.Zu[s][e] * slack;
      multipliers(kind, lower)[i] = lam;
      (lower ? sol_.sl[s] : sol_.su[s])[e] = slack;
      return false;
    };
    if (k > 0) {
      for (int j = 0; j < ndx_; ++j)
        if (check(qp::RowKind::x, j, qp_.lbx[s][j], qp_.ubx[s][j])) return verdict;
    }
    for (int i = 0; i < qp_.dims.nu[s]; ++i)
      if (check(qp::RowKind::u, i, qp_.lbu[s][i], qp_.ubu[s][i])) return verdict;
    for (int i = 0; i < rows; ++i)
      if (check(qp::RowKind::g, i, qp_.lg[s][i], qp_.ug[s][i])) return verdict;
    // The slacks' multipliers from their stationarity, eta = z + Z xi - lam (>= 0:
    // an active row's multiplier is at most the price, a violated side's equals z + Z xi).
    for (std::size_t j = 0; j < qp_.idxs[s].size(); ++j) {
      const auto e = static_cast<Eigen::Index>(j);
      const auto [lb, ub, lam_lb, lam_ub] = qp::row_sides(qp_, sol_, k, qp_.idxs[s][j]);
      sol_.lam_sl[s][e] = std::isfinite(lb) ? std::max(qp_.zl[s][e] + qp_.Zl[s][e] * sol_.sl[s][e] - lam_lb, 0.0) : 0.0;
      sol_.lam_su[s][e] = std::isfinite(ub) ? std::max(qp_.zu[s][e] + qp_.Zu[s][e] * sol_.su[s][e] - lam_ub, 0.0) : 0.0;
    }
  }
  return verdict;
}

bool RtiSqp::active_set_iterations(const Eigen::Ref<const Eigen::VectorXd>& dx0, int limit, int* count) {
  // Primal-dual active-set iterations on the input bounds: factorize with the
  // current guess, sweep, correct the guess; each costs one Riccati recursion.
  for (int it = 0; it < limit; ++it) {
    if (count != nullptr) ++*count;
    if (!factorize_predicted()) return false;
    if (!riccati_.forward(qp_, dx0, sol_)) return false;  // the active set does not fit x_0
    const Verdict v = verify_fast_solution(true);
    if (v == Verdict::confirmed) return true;
    if (v == Verdict::degenerate) return false;
  }
  return false;
}

void RtiSqp::record_active_set(const qp::OcpQpSolution& sol) {
  // Active: the multiplier exceeds both a floor and the row's gap to its bound.  An
  // interior point solution leaves multipliers of about mu / gap on rows near but
  // off their bounds (1e-6 at a gap of 1e-3), which a floor alone marks active.
  auto mark = [](Eigen::VectorXi& active, const Eigen::VectorXd& lam_lb, const Eigen::VectorXd& lam_ub,
                 const auto& v, const Eigen::VectorXd& lb, const Eigen::VectorXd& ub) {
    active.setZero();
    for (Eigen::Index i = 0; i < lam_lb.size(); ++i) {
      if (lam_lb[i] > std::max(kActiveMultiplier, v[i] - lb[i])) {
        active[i] = -1;
      } else if (lam_ub[i] > std::max(kActiveMultiplier, ub[i] - v[i])) {
        active[i] = 1;
      }
    }
  };
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    if (k < n_) {
      mark(active_u_[s], sol.lam_lbu[s], sol.lam_ubu[s], sol.u[s], qp_.lbu[s], qp_.ubu[s]);
    } else {
      active_u_[s].setZero();  // stage N has no input (kept sized nu so that shift() never reallocates)
    }
    mark(active_x_[s], sol.lam_lbx[s], sol.lam_ubx[s], sol.x[s], qp_.lbx[s], qp_.ubx[s]);
    const int rows = path_rows_[s];
    auto gv = gc_.head(rows);
    if (rows > 0) {
      gv.noalias() = qp_.C[s] * sol.x[s];
      if (qp_.dims.nu[s] > 0) gv.noalias() += qp_.D[s] * sol.u[s];
    }
    mark(active_g_[s], sol.lam_lg[s], sol.lam_ug[s], gv, qp_.lg[s], qp_.ug[s]);
    // Soft sides with a positive slack: priced (-2 / +2).
    for (std::size_t j = 0; j < qp_.idxs[s].size(); ++j) {
      const auto e = static_cast<Eigen::Index>(j);
      const int row = qp_.idxs[s][j];
      int& state = row < ndx_ ? active_x_[s][row] : active_g_[s][row - ndx_ - qp_.dims.nu[s]];
      if (sol.sl[s][e] > kActiveSlack) state = -2;
      if (sol.su[s][e] > kActiveSlack) state = 2;
    }
    if (k == 0) active_x_[s].setZero();
  }
}

void RtiSqp::apply_step(double alpha) {
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    xtmp_ = xs_.col(k);
    dx0_ = alpha * sol_.x[s];
    tangent_.plus(xtmp_, dx0_, xs_.col(k));
    if (k < n_) us_.col(k) += alpha * sol_.u[s];
  }
}

void RtiSqp::safe_control(Eigen::Ref<Eigen::VectorXd> u0) const {
  const std::span<const double> d = ocp_.stage_data(0);
  for (int i = 0; i < nu_; ++i) {
    const double ref = d[idx(nx_ + i)];
    u0[i] = std::clamp(std::isfinite(ref) ? ref : 0.0, ocp_.input_lower()[i], ocp_.input_upper()[i]);
  }
}

PrepareInfo RtiSqp::prepare() {
  PrepareInfo info;
  prepared_ = true;
  fast_ready_ = false;
  const auto t0 = std::chrono::steady_clock::now();
  const bool finite = linearize();
  const auto t1 = std::chrono::steady_clock::now();
  info.linearization_s = std::chrono::duration<double>(t1 - t0).count();
  if (!finite) {
    info.status = core::StatusCode::nan_detected;
    info.nan_origin = core::NanOrigin::model;
    info.message = "non-finite linearization (model or cost at the guess)";
    qp_ok_ = false;
    return info;
  }
  qp_ok_ = true;
  set_bounds();
  kkt_scale_ = qp::kkt_scale(qp_);  // the gradients are fixed until the next preparation
  if (options_.predict_active_set && options_.qp_solver == "structured") {
    // The active set of the QP at the predicted state (dx0 = 0): when the
    // measured state is close to the prediction, feedback is one sweep.
    dx0_.setZero();
    fast_ready_ = active_set_iterations(dx0_, options_.max_active_set_iterations, &info.active_set_iterations);
    prepared_sol_ok_ = false;
    if (!fast_ready_ && options_.seed_active_set) {
      // The QP at the predicted state by the interior point method, before the
      // measurement arrives: its active set replaces the failed prediction (the
      // cold first step and a changed active set cost the preparation, not the feedback).
      qp_.x0.setZero();
      qp_solver_->set_deadline(std::chrono::steady_clock::time_point::max());
      const qp::QpStats st = qp_solver_->solve(qp_, prepared_sol_);
      info.seed_qp_iterations = st.iterations;
      if (st.status == core::StatusCode::success) {
        prepared_sol_ok_ = true;
        record_active_set(prepared_sol_);
        // The interior point method marks every row of a stretch hugging a barrier
        // active; a few of them have negative multipliers in the equality form, and
        // the corrections drop and re-add neighbours for a while (N >= 150 on the obstacle).
        fast_ready_ = active_set_iterations(dx0_, options_.seed_active_set_iterations, &info.active_set_iterations);
      }
    }
    if (fast_ready_ && !prepared_sol_ok_) {
      prepared_sol_ = sol_;  // the sweep at the predicted state: the fallback's warm start
      prepared_sol_ok_ = true;
    }
    info.fast_path = fast_ready_;
    info.factorization_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count();
    for (int k = 0; k <= n_; ++k) {
      const std::size_t s = idx(k);
      info.predicted_active += static_cast<int>((active_u_[s].head(qp_.dims.nu[s]).array() != 0).count() +
                                                (active_x_[s].array() != 0).count() +
                                                (active_g_[s].head(path_rows_[s]).array() != 0).count());
    }
  }
  return info;
}

FeedbackInfo RtiSqp::feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0) {
  using Clock = std::chrono::steady_clock;
  const InjectedFault fault = fault_;
  fault_ = {};
  // An injected stall has already used up part of the time budget.
  const auto start = Clock::now() - std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(fault.stall_s));
  const bool has_deadline = options_.feedback_deadline_s > 0.0;
  const auto deadline = has_deadline ? start + std::chrono::duration_cast<Clock::duration>(
                                                   std::chrono::duration<double>(options_.feedback_deadline_s))
                                     : Clock::time_point::max();
  FeedbackInfo info;
  auto fall_back = [&](core::StatusCode code, core::NanOrigin origin, const char* message) {
    info.status = code;
    info.nan_origin = origin;
    info.message = message;
    if (has_solution_) {
      // The shifted previous solution's first input, clamped into the bounds.
      for (int i = 0; i < nu_; ++i) u0[i] = std::clamp(us_(i, 0), ocp_.input_lower()[i], ocp_.input_upper()[i]);
      info.source = ControlSource::shifted_previous;
    } else {
      safe_control(u0);
      info.source = ControlSource::safe_fallback;
    }
    if (!u0.allFinite()) {
      safe_control(u0);
      info.source = ControlSource::safe_fallback;
    }
    return info;
  };
  if (x0.size() != nx_) return fall_back(core::StatusCode::invalid_input, core::NanOrigin::none, "x0 has the wrong size");
  if (!x0.allFinite()) return fall_back(core::StatusCode::nan_detected, core::NanOrigin::input, "non-finite state");
  if (!prepared_) return fall_back(core::StatusCode::internal_error, core::NanOrigin::none, "feedback() before prepare()");
  prepared_ = false;
  if (!qp_ok_) return fall_back(core::StatusCode::nan_detected, core::NanOrigin::model, "the preparation failed");
  if (fault.qp_failure) {
    return fall_back(core::StatusCode::qp_numerical_failure, core::NanOrigin::none, "injected QP failure");
  }
  tangent_.minus(x0, xs_.col(0), dx0_);
  qp_.x0 = dx0_;
  bool solved = false;
  if (fast_ready_ && !(has_deadline && Clock::now() >= deadline)) {
    const bool fits = riccati_.forward(qp_, dx0_, sol_);
    const Verdict v = fits ? verify_fast_solution(false) : Verdict::changed;
    if (v == Verdict::confirmed || (fits && v != Verdict::degenerate && active_set_iterations(dx0_, options_.max_active_set_iterations))) {
      // Rounding in long chains of carried-back rows can cost accuracy: the
      // sweep counts as the QP solution only if its KKT residual says so,
      // relative to the gradients it balances (a first tick far from the plan
      // has |q| ~ 1e2 and a residual of 3e-8 at N = 100 on the obstacle).
      info.kkt = qp::kkt_residuals(qp_, sol_).max();
      const double tolerance = options_.fast_path_kkt_tolerance * kkt_scale_;
      if (info.kkt > tolerance && riccati_.refine_multipliers(qp_, sol_) &&
          verify_fast_solution(false) == Verdict::confirmed) {
        // The multipliers again from the sweep's primal solution (exact stationarity).
        info.kkt = qp::kkt_residuals(qp_, sol_).max();
      }
      if (info.kkt <= tolerance) {
        solved = true;
        info.fast_path = true;
        info.objective = qp::objective(qp_, sol_);
      }
    }
  }
  if (!solved) {
    if (has_deadline && Clock::now() >= deadline) {
      return fall_back(core::StatusCode::timeout, core::NanOrigin::none, "feedback deadline reached before the QP solve");
    }
    qp_solver_->set_deadline(deadline);
    const bool warm = options_.warm_start_qp && prepared_sol_ok_ && options_.qp_solver == "structured";
    if (warm) sol_ = prepared_sol_;
    const qp::QpStats st = qp_solver_->solve(qp_, sol_, warm);
    info.qp_iterations = st.iterations;
    info.kkt = st.kkt.max();
    info.objective = st.objective;
    if (st.status == core::StatusCode::qp_infeasible && elastic_solver_ && !(has_deadline && Clock::now() >= deadline)) {
      // No open loop for an infeasible QP: the same QP with its state and path rows
      // relaxed at a high price gives the least-violation control.
      elastic_solver_->set_deadline(deadline);
      if (!solve_relaxed(info)) {
        return fall_back(st.status, core::NanOrigin::none, "QP infeasible, and its relaxed form failed too");
      }
    } else if (st.status != core::StatusCode::success) {
      return fall_back(st.status, st.status == core::StatusCode::nan_detected ? core::NanOrigin::qp : core::NanOrigin::none,
                       st.message);
    }
  }
  if (has_deadline && Clock::now() > deadline) {
    return fall_back(core::StatusCode::timeout, core::NanOrigin::none, "feedback deadline exceeded");
  }
  if (info.source != ControlSource::relaxed) {
    for (int k = 0; k <= n_; ++k) {
      for (const Eigen::VectorXd* v : {&sol_.sl[idx(k)], &sol_.su[idx(k)]})
        if (v->size() > 0) info.max_slack = std::max(info.max_slack, v->maxCoeff());
    }
  }
  apply_step(1.0);
  record_active_set(sol_);
  has_solution_ = true;
  u0 = us_.col(0);
  if (info.source != ControlSource::relaxed)
    info.message = info.fast_path ? "predicted active set confirmed" : "interior point solve";
  return info;
}

bool RtiSqp::solve_relaxed(FeedbackInfo& info) {
  qp::OcpQp& e = elastic_qp_;
  e.x0 = qp_.x0;
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    if (k < n_) {
      e.A[s] = qp_.A[s];
      e.B[s] = qp_.B[s];
      e.b[s] = qp_.b[s];
    }
    e.Q[s] = qp_.Q[s];
    e.S[s] = qp_.S[s];
    e.R[s] = qp_.R[s];
    e.q[s] = qp_.q[s];
    e.r[s] = qp_.r[s];
    e.lbx[s] = qp_.lbx[s];
    e.ubx[s] = qp_.ubx[s];
    e.lbu[s] = qp_.lbu[s];
    e.ubu[s] = qp_.ubu[s];
    e.C[s] = qp_.C[s];
    e.D[s] = qp_.D[s];
    e.lg[s] = qp_.lg[s];
    e.ug[s] = qp_.ug[s];
  }
  const qp::QpStats st = elastic_solver_->solve(e, elastic_sol_);
  info.qp_iterations += st.iterations;
  if (st.status != core::StatusCode::success) return false;
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    sol_.x[s] = elastic_sol_.x[s];
    sol_.u[s] = elastic_sol_.u[s];
    if (k < n_) sol_.pi[s] = elastic_sol_.pi[s];
    sol_.lam_lbx[s] = elastic_sol_.lam_lbx[s];
    sol_.lam_ubx[s] = elastic_sol_.lam_ubx[s];
    sol_.lam_lbu[s] = elastic_sol_.lam_lbu[s];
    sol_.lam_ubu[s] = elastic_sol_.lam_ubu[s];
    sol_.lam_lg[s] = elastic_sol_.lam_lg[s];
    sol_.lam_ug[s] = elastic_sol_.lam_ug[s];
    // qp_'s own slacks are not this solution's (its rows are marked active by their multipliers).
    for (Eigen::VectorXd* v : {&sol_.sl[s], &sol_.su[s], &sol_.lam_sl[s], &sol_.lam_su[s]}) v->setZero();
    for (const Eigen::VectorXd* v : {&elastic_sol_.sl[s], &elastic_sol_.su[s]})
      if (v->size() > 0) info.max_slack = std::max(info.max_slack, v->maxCoeff());
  }
  info.status = core::StatusCode::success;
  info.source = ControlSource::relaxed;
  info.kkt = st.kkt.max();
  info.objective = st.objective;
  info.message = "QP infeasible: solved with its state and path rows relaxed";
  return true;
}

core::Trajectory RtiSqp::trajectory() const {
  core::Trajectory t;
  t.x = xs_;
  t.u = us_;
  t.t.resize(idx(n_ + 1));
  for (int k = 0; k <= n_; ++k) t.t[idx(k)] = ocp_.time_at(k);
  return t;
}

double RtiSqp::cost() const { return ocp_.cost(xs_, us_); }

double RtiSqp::max_defect() {
  tangent_.minus(ocp_.initial_state(), xs_.col(0), dx0_);
  double worst = dx0_.lpNorm<Eigen::Infinity>();
  for (int k = 0; k < n_; ++k) {
    rk4_.step(xs_.col(k), us_.col(k), ocp_.parameters(), ocp_.time_steps()[idx(k)], phi_);
    tangent_.minus(phi_, xs_.col(k + 1), dx0_);
    worst = std::max(worst, dx0_.lpNorm<Eigen::Infinity>());
  }
  return worst;
}

double RtiSqp::merit(const Eigen::MatrixXd& xs, const Eigen::MatrixXd& us, const Eigen::VectorXd& x0, double rho,
                     double* violation) {
  // l1 exact penalty: cost + rho (|defects|_1 + |x_0 - x0|_1 + hard bound and path
  // violations); soft constraints enter at their own price (the OCP's objective).
  double viol = 0.0;
  const bool soft_x = ocp_.state_bounds_soft().has_value();
  for (int k = 0; k < n_; ++k) {
    rk4_.step(xs.col(k), us.col(k), ocp_.parameters(), ocp_.time_steps()[idx(k)], phi_);
    tangent_.minus(phi_, xs.col(k + 1), dx0_);
    viol += dx0_.lpNorm<1>();
  }
  tangent_.minus(x0, xs.col(0), dx0_);
  viol += dx0_.lpNorm<1>();
  double bound_viol = 0.0;
  for (int k = 0; k <= n_; ++k) {
    for (int i = 0; i < nx_ && k > 0 && !soft_x; ++i)
      bound_viol += std::max(0.0, ocp_.state_lower()[i] - xs(i, k)) + std::max(0.0, xs(i, k) - ocp_.state_upper()[i]);
    for (int i = 0; i < nu_ && k < n_; ++i)
      bound_viol += std::max(0.0, ocp_.input_lower()[i] - us(i, k)) + std::max(0.0, us(i, k) - ocp_.input_upper()[i]);
    const int rows = path_rows_[idx(k)];
    if (rows == 0) continue;
    int row = 0;
    const Eigen::Ref<const Eigen::VectorXd> u = k == n_ ? Eigen::Ref<const Eigen::VectorXd>(zero_u_) : us.col(k);
    for (const core::PathConstraint& c : ocp_.path_constraints()) {
      if (!c.stages.contains(k, n_)) continue;
      const int m = c.function->size();
      c.function->evaluate(xs.col(k), u, ocp_.stage_data(k), gc_.segment(row, m));
      if (c.soft) gc_.segment(row, m).setZero();  // priced below
      row += m;
    }
    bound_viol += gc_.head(rows).cwiseMax(0.0).sum();
  }
  viol += bound_viol;
  if (violation) *violation = viol;
  const double penalty = ocp_.has_soft_constraints() ? ocp_.soft_violation(xs, us).penalty : 0.0;
  return ocp_.cost(xs, us) + penalty + rho * viol;
}

SqpResult RtiSqp::solve(const Eigen::VectorXd& x0) {
  if (x0.size() != nx_ || !x0.allFinite())
    throw core::ValidationError("rti.x0", "expected " + std::to_string(nx_) + " finite entries");
  SqpResult res;
  const auto start = std::chrono::steady_clock::now();
  double rho = 1.0;
  res.status = core::StatusCode::max_iterations;
  res.message = "iteration limit reached";
  for (int it = 0; it < options_.sqp_max_iterations; ++it) {
    if (!linearize()) {
      res.status = core::StatusCode::nan_detected;
      res.message = "non-finite linearization";
      break;
    }
    set_bounds();
    tangent_.minus(x0, xs_.col(0), qp_.x0);
    qp_solver_->set_deadline(qp::QpSolver::Clock::time_point::max());  // iterating has no deadline
    const qp::QpStats st = qp_solver_->solve(qp_, sol_);
    if (st.status != core::StatusCode::success) {
      res.status = st.status;
      res.message = std::string("QP: ") + st.message;
      break;
    }
    double step = 0.0, slope = 0.0, lam = 0.0;
    for (int k = 0; k <= n_; ++k) {
      const std::size_t s = idx(k);
      step = std::max(step, sol_.x[s].lpNorm<Eigen::Infinity>());
      slope += qp_.q[s].dot(sol_.x[s]);
      if (k < n_) {
        step = std::max(step, sol_.u[s].lpNorm<Eigen::Infinity>());
        slope += qp_.r[s].dot(sol_.u[s]);
        lam = std::max(lam, sol_.pi[s].lpNorm<Eigen::Infinity>());
      }
      for (const auto* v : {&sol_.lam_lbx[s], &sol_.lam_ubx[s], &sol_.lam_lbu[s], &sol_.lam_ubu[s], &sol_.lam_lg[s],
                            &sol_.lam_ug[s]})
        if (v->size() > 0) lam = std::max(lam, v->lpNorm<Eigen::Infinity>());
    }
    rho = std::max(rho, 2.0 * lam + 1.0);
    double viol0 = 0.0;
    const double phi0 = merit(xs_, us_, x0, rho, &viol0);
    // The soft penalty is convex along the step: its QP model at the full step less
    // its value now bounds its directional derivative from above.
    double soft_step = 0.0;
    for (int k = 0; k <= n_ && ocp_.has_soft_constraints(); ++k) {
      const std::size_t s = idx(k);
      for (Eigen::Index e = 0; e < sol_.sl[s].size(); ++e) {
        soft_step += qp_.zl[s][e] * sol_.sl[s][e] + 0.5 * qp_.Zl[s][e] * sol_.sl[s][e] * sol_.sl[s][e];
        soft_step += qp_.zu[s][e] * sol_.su[s][e] + 0.5 * qp_.Zu[s][e] * sol_.su[s][e] * sol_.su[s][e];
      }
    }
    if (ocp_.has_soft_constraints()) soft_step -= ocp_.soft_violation(xs_, us_).penalty;
    const double derivative = slope + soft_step - rho * viol0;
    double alpha = 1.0;
    int trials = 0;
    bool accepted = false;
    for (; trials < options_.max_line_search; ++trials) {
      for (int k = 0; k <= n_; ++k) {
        dx0_ = alpha * sol_.x[idx(k)];
        tangent_.plus(xs_.col(k), dx0_, xs_trial_.col(k));
        if (k < n_) us_trial_.col(k) = us_.col(k) + alpha * sol_.u[idx(k)];
      }
      double viol = 0.0;
      const double phi = merit(xs_trial_, us_trial_, x0, rho, &viol);
      if (std::isfinite(phi) && phi <= phi0 + options_.armijo * alpha * std::min(derivative, 0.0)) {
        accepted = true;
        break;
      }
      alpha *= 0.5;
    }
    if (!accepted) {
      // Near the solution rounding can defeat the Armijo test: accept a full step that is tiny.
      if (step <= std::sqrt(options_.sqp_tolerance)) {
        alpha = 1.0;
        for (int k = 0; k <= n_; ++k) {
          dx0_ = sol_.x[idx(k)];
          tangent_.plus(xs_.col(k), dx0_, xs_trial_.col(k));
          if (k < n_) us_trial_.col(k) = us_.col(k) + sol_.u[idx(k)];
        }
      } else {
        res.status = core::StatusCode::no_progress;
        res.message = "line search failed";
        break;
      }
    }
    xs_.swap(xs_trial_);
    us_.swap(us_trial_);
    xs_trial_ = xs_;
    us_trial_ = us_;
    has_solution_ = true;
    record_active_set(sol_);
    double viol = 0.0;
    res.cost = merit(xs_, us_, x0, 0.0, &viol);
    res.iterations = it + 1;
    res.step = alpha * step;
    res.violation = viol;
    IterationRecord rec;
    rec.iteration = it + 1;
    rec.objective = res.cost;
    rec.primal_infeasibility = viol;
    rec.dual_infeasibility = st.kkt.stationarity;
    rec.line_search_trials = trials;
    rec.alpha_primal = alpha;
    rec.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    res.log.push_back(rec);
    if (alpha * step <= options_.sqp_tolerance && viol <= options_.sqp_tolerance * 10.0) {
      res.status = core::StatusCode::success;
      res.message = "converged";
      break;
    }
  }
  res.cost = cost() + (ocp_.has_soft_constraints() ? ocp_.soft_violation(xs_, us_).penalty : 0.0);
  prepared_ = false;
  return res;
}

}  // namespace ocplab::backends::rti
