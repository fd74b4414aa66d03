#include "backends/altro/altro_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/interrupt.hpp"
#include "backends/altro/projection.hpp"
#include "backends/transcription/transcription.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::altro {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
/// The projection is tried from AL iterates with c_max up to this (a Newton method
/// needs a nearby feasible point).
constexpr double kProjectionReach = 1e-2;
/// The trust region of x_0's free components: a step changes each by at most this
/// fraction of its range.  Chosen by measurement (docs/altro.md, "Minimum time"): without
/// it the first Newton steps (the Gauss-Newton curvature weight / (2T) of the cost weight T
/// makes the unconstrained step -2T) drive T far below the minimum time and the AL reaches
/// penalty_max before it recovers; with 0.1 step_min_time and obstacle_min_time fail, with
/// 0.005-0.05 they succeed at final times 0.1-2 % apart.
constexpr double kFreeInitialRadius = 0.02;

/// The PHR augmented-Lagrangian term of one row and its multiplier-like
/// coefficient lambda + mu c (0 for an inactive inequality).
///
/// A soft inequality (price l1 v + l2/2 v^2 on its violation v) is the row
/// c - xi <= 0 with a slack xi >= 0 costing l1 xi + l2/2 xi^2.  Its AL term, the PHR
/// term of c - xi plus the slack's price, minimized over xi >= 0 in closed form:
///
///   phi(xi) = l1 xi + l2/2 xi^2 + (max(0, lambda + mu (c - xi))^2 - lambda^2) / (2 mu)
///   phi'(xi) = l1 + l2 xi - max(0, lambda + mu (c - xi)),  increasing in xi (convex).
///
/// With t = lambda + mu c: if t <= l1, phi'(0) >= 0 and xi* = 0, the term is the hard
/// row's.  If t > l1, phi'(xi*) = 0 gives l1 + l2 xi* = t - mu xi*, so
///
///   xi* = (t - l1) / (mu + l2),   value = l1 xi* + l2/2 xi*^2 + (tau^2 - lambda^2) / (2 mu),
///   tau = lambda + mu (c - xi*) = l1 + l2 xi*.
///
/// By the envelope theorem d(value)/dc = tau (the coefficient, continuous at t = l1,
/// where xi* = 0 and tau = l1), and d tau / dc = l2 mu / (mu + l2) (the curvature: mu
/// and l2 in series; 0 for a pure L1 price, where the term is linear in c).  So the
/// term is Huber-like: -lambda^2/(2 mu) while t <= 0, the quadratic PHR piece for
/// 0 < t <= l1, then a piece of curvature mu l2/(mu + l2) (linear for l2 = 0).  The
/// multiplier update lambda <- max(0, lambda + mu (c - xi*)) = min(max(0, t), l1 + l2 xi*)
/// is the hard row's capped at l1 + l2 xi*: the exact penalty's dual box
/// 0 <= lambda <= l1 (+ l2 v).  The row's residual for the AL's convergence test is
/// that of the relaxed row, max(0, c - xi*) = (l1 + l2 c - lambda)/(mu + l2) when xi* > 0:
/// it measures the multiplier's distance from its cap, not the accepted violation xi*,
/// which only the cost pays for.  With l1 above the row's optimal multiplier t stays
/// below l1, xi* = 0, and the iteration is the hard problem's (the penalty is exact).
struct AlTerm {
  double value = 0.0;
  double coefficient = 0.0;  // d(term)/dc: also the updated multiplier
  double curvature = 0.0;    // d(coefficient)/dc (the Gauss-Newton weight of the row)
  double slack = 0.0;        // xi* of a soft row (0 for a hard one)
};
AlTerm al_term(double c, double lambda, double mu, bool equality, const core::SoftPenalty* soft = nullptr) {
  const double t = lambda + mu * c;
  if (equality) return {lambda * c + 0.5 * mu * c * c, t, mu, 0.0};
  if (soft != nullptr && t > soft->l1) {
    const double xi = (t - soft->l1) / (mu + soft->l2);
    const double tau = soft->l1 + soft->l2 * xi;
    return {soft->l1 * xi + 0.5 * soft->l2 * xi * xi + (tau * tau - lambda * lambda) / (2.0 * mu), tau,
            mu * soft->l2 / (mu + soft->l2), xi};
  }
  if (t > 0.0) return {(t * t - lambda * lambda) / (2.0 * mu), t, mu, 0.0};
  return {-lambda * lambda / (2.0 * mu), 0.0, 0.0, 0.0};
}

/// A row's residual for the AL's tests: |c| for an equality, else max(0, c - xi*) (xi* of
/// a soft row at the current multiplier and penalty; 0 for a hard one).
double relaxed_violation(double c, double lambda, double mu, bool equality, const core::SoftPenalty* soft) {
  if (equality || soft == nullptr) return violation(c, equality);
  return std::max(0.0, c - al_term(c, lambda, mu, false, soft).slack);
}

}  // namespace

const core::EnumTable<AltroOptions::InfeasibleStart>& infeasible_start_table() {
  using M = AltroOptions::InfeasibleStart;
  static const core::EnumTable<M> table("infeasible start", {{M::automatic, "auto"}, {M::yes, "yes"}, {M::no, "no"}},
                                        {{M::yes, "true"}, {M::no, "false"}});
  return table;
}

const core::OptionTable<AltroOptions>& altro_option_table() {
  using T = core::OptionTable<AltroOptions>;
  using R = core::RealRange;
  using O = AltroOptions;
  constexpr int kMany = 1000000000;
  static const T table(
      "backend altro",
      {T::integer("max_iterations_inner", &O::max_iterations_inner, 1, kMany, "iLQR iterations per AL iteration"),
       T::integer("max_iterations_outer", &O::max_iterations_outer, 1, kMany, "AL iterations"),
       T::integer("max_iterations_total", &O::max_iterations_total, 1, kMany, "iLQR iterations over the solve"),
       T::real("constraint_tolerance", &O::constraint_tolerance, R::positive(),
               "c_max of the returned trajectory (defects included)"),
       T::real("cost_tolerance", &O::cost_tolerance, R::positive(), "abs(J_prev - J) that ends an iLQR solve"),
       T::real("cost_tolerance_intermediate", &O::cost_tolerance_intermediate, R::positive(),
               "relative cost change that ends the early AL iterations' iLQR solves"),
       T::real("gradient_tolerance", &O::gradient_tolerance, R::positive(), "iLQR gradient measure"),
       T::real("penalty_initial", &O::penalty_initial, R::positive(), "mu_0"),
       T::real("penalty_scaling", &O::penalty_scaling, R::greater_than(1.0), "phi: penalty growth per AL iteration"),
       T::real("penalty_max", &O::penalty_max, R::positive(), "largest penalty (>= penalty_initial)"),
       T::flag("penalty_per_row", &O::penalty_per_row, "raise only the rows violated beyond the target"),
       T::flag("projection", &O::projection, "active-set projection after the AL stage"),
       T::real("projection_switch", &O::projection_switch, R::positive(), "c_max that hands over to the projection"),
       T::integer("max_projection_iterations", &O::max_projection_iterations, 1, kMany, "projection Newton steps"),
       T::enumeration("infeasible_start", &O::infeasible_start, infeasible_start_table(),
                      "slack inputs from the guess's states (auto: when the OCP has path constraints)"),
       T::real("slack_weight", &O::slack_weight, R::positive(), "R_s = slack_weight I"),
       T::real("slack_tolerance", &O::slack_tolerance, R::positive(), "slacks below this end the infeasible phase"),
       T::real("regularization_min", &O::regularization_min, R::positive(), "smallest rho added to Q_uu"),
       T::real("regularization_max", &O::regularization_max, R::positive(), "largest rho (> regularization_min)"),
       T::real("regularization_scaling", &O::regularization_scaling, R::greater_than(1.0), "rho's update factor"),
       T::integer("max_line_search", &O::max_line_search, 1, kMany, "line search halvings"),
       T::real("line_search_lower", &O::line_search_lower, R::nonnegative(),
               "accepted ratio of actual to expected improvement, lower end"),
       T::real("line_search_upper", &O::line_search_upper, R::positive(), "upper end (> line_search_lower)"),
       T::real("max_time_s", &O::max_time_s, R::nonnegative(), "wall-time limit [s] (0 = none)"),
       T::integer("substeps", [](auto& o) -> auto& { return o.rk4.substeps; }, 1, kMany, "RK4 steps per interval"),
       T::flag("verbose", &O::verbose, "one line per iLQR iteration on stdout")});
  return table;
}

bool AltroOptions::is_valid(std::string* error) const {
  if (!altro_option_table().is_valid(*this, error)) return false;
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  if (!(penalty_max >= penalty_initial)) return fail("penalty_max: must be >= penalty_initial");
  if (!(regularization_max > regularization_min)) return fail("regularization_max: must be > regularization_min");
  if (!(line_search_upper > line_search_lower)) return fail("line_search_upper: must be > line_search_lower");
  std::string sub;
  if (!rk4.is_valid(&sub)) return fail("rk4." + sub);
  return true;
}

std::string AltroSolver::unsupported(const core::Ocp& ocp) { return AltroProblem::unsupported(ocp); }

const AltroOptions& AltroSolver::validated(const AltroOptions& options) {
  std::string error;
  if (!options.is_valid(&error)) throw core::ValidationError("altro", error);
  return options;
}

AltroSolver::AltroSolver(const core::Ocp& ocp, const AltroOptions& options)
    : options_(validated(options)), problem_(ocp), functions_(problem_, options.rk4), workspace_(problem_) {
  enter_phase(false);
  set_penalty(mu_);  // every row at the default penalty until initialize()
}

AltroSolver::~AltroSolver() = default;

void AltroSolver::enter_phase(bool slacks) {
  phase_ = &workspace_.phase(slacks);
  for (StageFactors& s : phase_->stages) {
    s.k.setZero();
    s.d.setZero();
  }
  phase_->initial.step.setZero();
}

// --- The augmented Lagrangian -------------------------------------------------

double AltroSolver::stage_lagrangian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& w) {
  const int nu = problem_.nu(), ns = k < problem_.horizon() ? slack_count() : 0;
  StageRows& r = rows(k);
  double j = functions_.cost(k, x, w);
  if (ns > 0) j += 0.5 * options_.slack_weight * w.segment(nu, ns).squaredNorm();
  functions_.box_values(k, x, w, r.c.box);
  const std::vector<BoxRow>& list = problem_.boxes(k);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const auto ii = static_cast<Eigen::Index>(i);
    j += al_term(r.c.box[ii], r.lam_box[ii], r.mu_box[ii], list[i].equality, list[i].soft).value;
  }
  for (int i = 0; i < ns; ++i) {
    r.c_slack[i] = w[nu + i];
    j += al_term(r.c_slack[i], r.lam_slack[i], mu_slack_, true).value;
  }
  const int general = problem_.general_rows(k);
  if (general > 0) {
    functions_.general_constraints(k, x, w, r.c.gen, nullptr);
    for (int i = 0; i < general; ++i)
      j += al_term(r.c.gen[i], r.lam_gen[i], r.mu_gen[i], problem_.general_equality(k, i), problem_.general_soft(k, i))
               .value;
  }
  return j;
}

double AltroSolver::augmented_lagrangian() {
  const Iterate& it = iterate();
  double j = 0.0;
  for (int k = 0; k <= problem_.horizon(); ++k) j += stage_lagrangian(k, it.x.col(k), it.w.col(k));
  return j;
}

void AltroSolver::refresh_constraints() {
  const Iterate& it = iterate();
  for (int k = 0; k <= problem_.horizon(); ++k) stage_lagrangian(k, it.x.col(k), it.w.col(k));
}

void AltroSolver::update_multipliers() {
  for (int k = 0; k <= problem_.horizon(); ++k) {
    StageRows& s = rows(k);
    const std::vector<BoxRow>& list = problem_.boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      // lambda + mu c, projected (inequalities) and capped (soft rows): the term's coefficient.
      s.lam_box[ii] = al_term(s.c.box[ii], s.lam_box[ii], s.mu_box[ii], list[i].equality, list[i].soft).coefficient;
    }
    if (k < problem_.horizon() && slack_count() > 0)
      for (int i = 0; i < s.lam_slack.size(); ++i) s.lam_slack[i] = s.lam_slack[i] + mu_slack_ * s.c_slack[i];
    for (int i = 0; i < problem_.general_rows(k); ++i) {
      s.lam_gen[i] = al_term(s.c.gen[i], s.lam_gen[i], s.mu_gen[i], problem_.general_equality(k, i),
                             problem_.general_soft(k, i))
                         .coefficient;
    }
  }
}

void AltroSolver::set_penalty(double mu) {
  mu_ = mu_slack_ = mu;
  for (StageRows& s : workspace_.rows) {
    s.mu_box.setConstant(mu);
    s.mu_gen.setConstant(mu);
  }
}

void AltroSolver::grow_penalties(double threshold) {
  const double phi = options_.penalty_scaling, cap = options_.penalty_max;
  const bool slack = slack_count() > 0;
  double largest = 0.0;
  for (int k = 0; k <= problem_.horizon(); ++k) {
    StageRows& s = rows(k);
    const std::vector<BoxRow>& list = problem_.boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      if (!slack && relaxed_violation(s.c.box[ii], s.lam_box[ii], s.mu_box[ii], list[i].equality, list[i].soft) > threshold)
        s.mu_box[ii] = std::min(s.mu_box[ii] * phi, cap);
      largest = std::max(largest, s.mu_box[ii]);
    }
    for (int i = 0; i < problem_.general_rows(k); ++i) {
      if (!slack && relaxed_violation(s.c.gen[i], s.lam_gen[i], s.mu_gen[i], problem_.general_equality(k, i),
                                      problem_.general_soft(k, i)) > threshold)
        s.mu_gen[i] = std::min(s.mu_gen[i] * phi, cap);
      largest = std::max(largest, s.mu_gen[i]);
    }
  }
  if (slack) mu_slack_ = std::min(mu_slack_ * phi, cap);
  mu_ = largest;
}

double AltroSolver::constraint_violation() {
  double v = 0.0;
  for (int k = 0; k <= problem_.horizon(); ++k) {
    const StageRows& s = rows(k);
    const std::vector<BoxRow>& list = problem_.boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      v = std::max(v, relaxed_violation(s.c.box[ii], s.lam_box[ii], s.mu_box[ii], list[i].equality, list[i].soft));
    }
    for (int i = 0; i < problem_.general_rows(k); ++i)
      v = std::max(v, relaxed_violation(s.c.gen[i], s.lam_gen[i], s.mu_gen[i], problem_.general_equality(k, i),
                                        problem_.general_soft(k, i)));
    if (k < problem_.horizon() && slack_count() > 0)
      for (int i = 0; i < s.c_slack.size(); ++i) v = std::max(v, violation(s.c_slack[i], true));
  }
  return std::isfinite(v) ? v : kInf;
}

double AltroSolver::hard_violation() const {
  double v = 0.0;
  for (int k = 0; k <= problem_.horizon(); ++k) {
    const StageRows& s = rows(k);
    const std::vector<BoxRow>& list = problem_.boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i)
      if (list[i].soft == nullptr) v = std::max(v, violation(s.c.box[static_cast<Eigen::Index>(i)], list[i].equality));
    for (int i = 0; i < problem_.general_rows(k); ++i)
      if (problem_.general_soft(k, i) == nullptr) v = std::max(v, violation(s.c.gen[i], problem_.general_equality(k, i)));
    if (k < problem_.horizon() && slack_count() > 0)
      for (int i = 0; i < s.c_slack.size(); ++i) v = std::max(v, violation(s.c_slack[i], true));
  }
  return std::isfinite(v) ? v : kInf;
}

void AltroSolver::soft_shifts(std::vector<RowValues>& shifts) const {
  shifts.resize(static_cast<std::size_t>(problem_.horizon() + 1));
  for (int k = 0; k <= problem_.horizon(); ++k) {
    const StageRows& s = rows(k);
    RowValues& out = shifts[static_cast<std::size_t>(k)];
    out.box = Eigen::VectorXd::Zero(s.c.box.size());
    out.gen = Eigen::VectorXd::Zero(s.c.gen.size());
    const std::vector<BoxRow>& list = problem_.boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      if (list[i].soft && al_term(s.c.box[ii], s.lam_box[ii], s.mu_box[ii], false, list[i].soft).slack > 0.0)
        out.box[ii] = std::max(0.0, s.c.box[ii]);
    }
    for (int i = 0; i < problem_.general_rows(k); ++i) {
      const core::SoftPenalty* soft = problem_.general_soft(k, i);
      if (soft && al_term(s.c.gen[i], s.lam_gen[i], s.mu_gen[i], false, soft).slack > 0.0)
        out.gen[i] = std::max(0.0, s.c.gen[i]);
    }
  }
}

double AltroSolver::max_defect() { return functions_.max_defect(iterate().x, iterate().w); }

// --- iLQR -----------------------------------------------------------------------

void AltroSolver::dynamics(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w,
                           Eigen::Ref<Eigen::VectorXd> x_next) {
  const int nu = problem_.nu(), ns = slack_count();
  const Eigen::VectorXd& phi = functions_.step(k, x, w.head(nu));
  if (ns > 0) {
    problem_.tangent().plus(phi, w.segment(nu, ns), x_next);
  } else {
    x_next = phi;
  }
}

void AltroSolver::expand_rows(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                              const Eigen::Ref<const Eigen::VectorXd>& w) {
  const int ndx = problem_.ndx(), nu = problem_.nu(), ns = k < problem_.horizon() ? slack_count() : 0;
  StageRows& r = rows(k);
  StageFactors& s = factors(k);
  functions_.box_values(k, x, w, r.c.box);
  const std::vector<BoxRow>& list = problem_.boxes(k);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const BoxRow& b = list[i];
    const auto ii = static_cast<Eigen::Index>(i);
    const AlTerm t = al_term(r.c.box[ii], r.lam_box[ii], r.mu_box[ii], b.equality, b.soft);
    if (t.coefficient == 0.0 && t.curvature == 0.0) continue;
    s.e.gz[b.z] += t.coefficient * b.sign;
    s.e.hzz(b.z, b.z) += t.curvature;
  }
  for (int i = 0; i < ns; ++i) {
    r.c_slack[i] = w[nu + i];
    const int z = ndx + nu + i;
    s.e.gz[z] += al_term(r.c_slack[i], r.lam_slack[i], mu_slack_, true).coefficient;
    s.e.hzz(z, z) += mu_slack_;
  }
  const int general = problem_.general_rows(k);
  if (general > 0) {
    functions_.general_constraints(k, x, w, r.c.gen, &s.jac_gen);
    for (int i = 0; i < general; ++i) {
      const AlTerm t =
          al_term(r.c.gen[i], r.lam_gen[i], r.mu_gen[i], problem_.general_equality(k, i), problem_.general_soft(k, i));
      if (t.coefficient == 0.0 && t.curvature == 0.0) continue;
      const auto a = s.jac_gen.row(i);
      s.e.gz.noalias() += t.coefficient * a.transpose();
      s.e.hzz.noalias() += t.curvature * a.transpose() * a;
    }
  }
}

bool AltroSolver::expand() {
  const int n = problem_.horizon(), nu = problem_.nu(), ns = slack_count();
  const Iterate& it = iterate();
  bool finite = true;
  for (int k = 0; k <= n; ++k) {
    StageExpansion& e = factors(k).e;
    const auto x = it.x.col(k);
    const auto w = it.w.col(k);
    functions_.cost_expansion(k, x, w, e.hzz, e.gz);
    if (k < n && ns > 0) {
      e.gz.tail(ns) = options_.slack_weight * w.segment(nu, ns);
      e.hzz.bottomRightCorner(ns, ns).diagonal().array() += options_.slack_weight;
    }
    expand_rows(k, x, w);
    if (k < n) {
      // A = E+(phi) Fx E(x_k), B = [E+(phi) Fu, I (slacks)].
      const Eigen::VectorXd& phi = functions_.step_with_jacobians(k, x, w.head(nu));
      functions_.tangent_jacobians(phi, e.a, e.b.leftCols(nu));
      if (ns > 0) e.b.rightCols(ns).setIdentity();
      finite = finite && e.a.allFinite() && e.b.allFinite();
    }
    finite = finite && e.hzz.allFinite() && e.gz.allFinite();
  }
  return finite;
}

bool AltroSolver::backward_pass(double rho) {
  const int n = problem_.horizon(), ndx = problem_.ndx(), nw = this->nw();
  RiccatiBuffers& r = phase_->riccati;
  dv1_ = dv2_ = 0.0;
  const StageExpansion& last = factors(n).e;
  r.vxx = last.hzz.topLeftCorner(ndx, ndx);
  r.vx = last.gz.head(ndx);
  for (int k = n - 1; k >= 0; --k) {
    StageFactors& s = factors(k);
    const Eigen::MatrixXd& a = s.e.a;
    const Eigen::MatrixXd& b = s.e.b;
    r.qx = s.e.gz.head(ndx);
    r.qx.noalias() += a.transpose() * r.vx;
    r.qu = s.e.gz.tail(nw);
    r.qu.noalias() += b.transpose() * r.vx;
    r.atv.noalias() = a.transpose().lazyProduct(r.vxx);
    r.btv.noalias() = b.transpose().lazyProduct(r.vxx);
    r.qxx = s.e.hzz.topLeftCorner(ndx, ndx);
    r.qxx.noalias() += r.atv.lazyProduct(a);
    r.quu = s.e.hzz.bottomRightCorner(nw, nw);
    r.quu.noalias() += r.btv.lazyProduct(b);
    r.qux = s.e.hzz.bottomLeftCorner(nw, ndx);
    r.qux.noalias() += r.btv.lazyProduct(a);
    r.quu_reg = r.quu;
    r.quu_reg.diagonal().array() += rho;
    r.llt.compute(r.quu_reg);
    if (r.llt.info() != Eigen::Success) return false;
    s.k = -r.qux;
    r.llt.solveInPlace(s.k);
    s.d = -r.qu;
    r.llt.solveInPlace(s.d);
    // V = Q + K^T Quu K + K^T Qux + Qux^T K (and the linear terms alike).
    r.quu_d.noalias() = r.quu * s.d;
    r.vx = r.qx;
    r.vx.noalias() += s.k.transpose() * r.quu_d;
    r.vx.noalias() += s.k.transpose() * r.qu;
    r.vx.noalias() += r.qux.transpose() * s.d;
    r.btv.noalias() = r.quu.lazyProduct(s.k);  // reuse: Quu K
    r.vxx = r.qxx;
    r.vxx.noalias() += s.k.transpose().lazyProduct(r.btv);
    r.vxx.noalias() += s.k.transpose().lazyProduct(r.qux);
    r.vxx.noalias() += r.qux.transpose().lazyProduct(s.k);
    for (int i = 0; i < ndx; ++i) {
      for (int j = 0; j < i; ++j) r.vxx(i, j) = r.vxx(j, i) = 0.5 * (r.vxx(i, j) + r.vxx(j, i));
    }
    dv1_ += s.d.dot(r.qu);
    dv2_ += 0.5 * s.d.dot(r.quu_d);
  }
  if (!r.vxx.allFinite() || !r.vx.allFinite()) return false;
  return problem_.free_initial().empty() || step_free_initial(rho);
}

bool AltroSolver::step_free_initial(double rho) {
  // x_0's free components are variables of V_0(dx_0) = vx^T dx_0 + 1/2 dx_0^T vxx dx_0,
  // the recursion's last value function (the cost-to-go of the closed-loop policy, so the
  // step accounts for how the gains respond): its Newton step (rho on the diagonal, as on
  // Q_uu) on the components not held at a bound by a gradient pointing out of their range,
  // shortened to stay in the ranges and to change none by more than kFreeInitialRadius of
  // its range.  Its expected change joins the inputs'.
  const std::vector<FreeInitialComponent>& free = problem_.free_initial();
  const RiccatiBuffers& r = phase_->riccati;
  InitialStep& s = phase_->initial;
  const auto x0 = iterate().x.col(0);
  const auto m = static_cast<Eigen::Index>(free.size());
  auto held = [&](Eigen::Index i) {
    const FreeInitialComponent& f = free[static_cast<std::size_t>(i)];
    const double g = r.vx[f.z], v = x0[f.var], eps = 1e-12 * (1.0 + std::abs(v));
    return (v <= f.lower + eps && g > 0.0) || (v >= f.upper - eps && g < 0.0);
  };
  for (Eigen::Index i = 0; i < m; ++i) {
    const int zi = free[static_cast<std::size_t>(i)].z;
    const bool hi = held(i);
    s.gradient[i] = hi ? 0.0 : r.vx[zi];
    for (Eigen::Index j = 0; j < m; ++j) {
      const bool off = hi || held(j);
      s.hessian(i, j) = off ? (i == j ? 1.0 : 0.0) : r.vxx(zi, free[static_cast<std::size_t>(j)].z) + (i == j ? rho : 0.0);
    }
  }
  s.llt.compute(s.hessian);
  if (s.llt.info() != Eigen::Success) return false;
  s.step = -s.gradient;
  s.llt.solveInPlace(s.step);
  double beta = 1.0;  // the largest fraction of the step in the ranges and the trust region
  for (Eigen::Index i = 0; i < m; ++i) {
    const FreeInitialComponent& f = free[static_cast<std::size_t>(i)];
    const double v = x0[f.var];
    if (s.step[i] > 0.0) beta = std::min(beta, (f.upper - v) / s.step[i]);
    if (s.step[i] < 0.0) beta = std::min(beta, (f.lower - v) / s.step[i]);
    if (s.step[i] != 0.0) beta = std::min(beta, kFreeInitialRadius * (f.upper - f.lower) / std::abs(s.step[i]));
  }
  s.step *= std::max(beta, 0.0);
  double quadratic = 0.0;
  for (Eigen::Index i = 0; i < m; ++i)
    for (Eigen::Index j = 0; j < m; ++j)
      quadratic += s.step[i] * r.vxx(free[static_cast<std::size_t>(i)].z, free[static_cast<std::size_t>(j)].z) * s.step[j];
  dv1_ += s.gradient.dot(s.step);
  dv2_ += 0.5 * quadratic;
  return s.step.allFinite();
}

double AltroSolver::rollout(double alpha) {
  const int n = problem_.horizon();
  Iterate& it = iterate();
  Eigen::VectorXd& dx = workspace_.dx;
  it.x_trial.col(0) = it.x.col(0);
  const std::vector<FreeInitialComponent>& free = problem_.free_initial();
  for (std::size_t i = 0; i < free.size(); ++i) {
    const FreeInitialComponent& f = free[i];
    const double step = alpha * phase_->initial.step[static_cast<Eigen::Index>(i)];
    it.x_trial(f.var, 0) = std::clamp(it.x(f.var, 0) + step, f.lower, f.upper);
  }
  for (int k = 0; k < n; ++k) {
    const StageFactors& s = factors(k);
    problem_.tangent().minus(it.x_trial.col(k), it.x.col(k), dx);
    auto wt = it.w_trial.col(k);
    wt = it.w.col(k) + alpha * s.d;
    wt.noalias() += s.k * dx;
    dynamics(k, it.x_trial.col(k), wt, it.x_trial.col(k + 1));
    if (!it.x_trial.col(k + 1).allFinite() || it.x_trial.col(k + 1).cwiseAbs().maxCoeff() > 1e8) return kInf;
  }
  double j = 0.0;
  for (int k = 0; k <= n; ++k) j += stage_lagrangian(k, it.x_trial.col(k), it.w_trial.col(k));
  return std::isfinite(j) ? j : kInf;
}

void AltroSolver::accept_trial() {
  Iterate& it = iterate();
  it.x.swap(it.x_trial);
  it.w.swap(it.w_trial);
}

double AltroSolver::gradient_measure() const {
  const int n = problem_.horizon();
  const Iterate& it = iterate();
  double g = 0.0;
  for (int k = 0; k < n; ++k) {
    double term = (factors(k).d.array().abs() / (it.w.col(k).array().abs() + 1.0)).maxCoeff();
    // x_0's free components count as stage 0's inputs.
    const std::vector<FreeInitialComponent>& free = problem_.free_initial();
    for (std::size_t i = 0; k == 0 && i < free.size(); ++i)
      term = std::max(term, std::abs(phase_->initial.step[static_cast<Eigen::Index>(i)]) / (std::abs(it.x(free[i].var, 0)) + 1.0));
    g += term;
  }
  return g / n;
}

bool AltroSolver::out_of_time() const {
  return options_.max_time_s > 0.0 &&
         std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() > options_.max_time_s;
}

void AltroSolver::record(AltroResult& result, double objective, double viol, double gradient, int trials,
                         double alpha) {
  IterationRecord r;
  r.iteration = result.ilqr_iterations;
  r.objective = objective;
  r.primal_infeasibility = viol;
  r.dual_infeasibility = gradient;
  r.mu = mu_;
  r.line_search_trials = trials;
  r.alpha_primal = alpha;
  r.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (options_.verbose) {
    std::printf("altro %4d  %s  J_AL %.8e  c_max %.2e  grad %.2e  mu %.1e  alpha %.3g (%d)\n", r.iteration,
                slack_count() > 0 ? "infeasible" : "          ", objective, viol, gradient, mu_, alpha, trials);
  }
  if (options_.progress) options_.progress(r);
  result.log.push_back(r);
  core::interruption_point();
}

// --- Starting points, multipliers, the infeasible start ------------------------

void AltroSolver::initialize(const core::Trajectory& guess) {
  const core::Ocp& ocp = problem_.ocp();
  const int n = problem_.horizon(), nx = problem_.nx(), nu = problem_.nu();
  if (guess.x.rows() != nx || guess.x.cols() != n + 1)
    throw core::ValidationError("guess.x", "expected " + std::to_string(nx) + " x " + std::to_string(n + 1));
  if (guess.u.rows() != nu || guess.u.cols() < n)
    throw core::ValidationError("guess.u", "expected " + std::to_string(nu) + " x " + std::to_string(n));
  if (!guess.x.allFinite() || !guess.u.allFinite()) throw core::ValidationError("guess", "non-finite entries");
  for (StageRows& s : workspace_.rows) {
    s.lam_box.setZero();
    s.lam_gen.setZero();
    s.lam_slack.setZero();
  }
  const bool slacks = options_.infeasible_start == AltroOptions::InfeasibleStart::yes ||
                      (options_.infeasible_start == AltroOptions::InfeasibleStart::automatic &&
                       !ocp.path_constraints().empty());
  enter_phase(slacks);
  set_penalty(options_.penalty_initial);
  Iterate& it = iterate();
  it.w.setZero();
  it.w.topLeftCorner(nu, n) = guess.u.leftCols(n);
  if (slacks) {
    it.x = guess.x;
    problem_.initial_state(guess.x.col(0), it.x.col(0));
    for (const int q : ocp.model().quaternion_offsets())
      for (int k = 0; k <= n; ++k) it.x.col(k).segment<4>(q).normalize();
    // Slacks that reproduce the guess: s_k = x_{k+1} (-) Phi(x_k, u_k).
    for (int k = 0; k < n; ++k) {
      problem_.tangent().minus(it.x.col(k + 1), functions_.step(k, it.x.col(k), it.w.col(k).head(nu)), workspace_.dx);
      it.w.col(k).segment(nu, slack_count()) = workspace_.dx;
    }
  } else {
    problem_.initial_state(guess.x.col(0), it.x.col(0));
    for (int k = 0; k < n; ++k) dynamics(k, it.x.col(k), it.w.col(k), it.x.col(k + 1));
  }
  it.x_trial = it.x;
  it.w_trial = it.w;
}

void AltroSolver::initialize_warm(const core::Trajectory& previous, std::span<const double> multipliers,
                                  double penalty) {
  const AltroOptions::InfeasibleStart mode = options_.infeasible_start;
  options_.infeasible_start = AltroOptions::InfeasibleStart::no;
  initialize(previous);
  options_.infeasible_start = mode;
  if (static_cast<int>(multipliers.size()) != multiplier_count())
    throw core::ValidationError("warm.multipliers", "expected " + std::to_string(multiplier_count()) + " entries");
  std::size_t i = 0;
  for (StageRows& s : workspace_.rows) {
    for (Eigen::Index r = 0; r < s.lam_box.size(); ++r) s.lam_box[r] = multipliers[i++];
    for (Eigen::Index r = 0; r < s.lam_gen.size(); ++r) s.lam_gen[r] = multipliers[i++];
  }
  if (std::isfinite(penalty) && penalty > 0.0) set_penalty(std::min(penalty, options_.penalty_max));
}

int AltroSolver::multiplier_count() const {
  int m = 0;
  for (const StageRows& s : workspace_.rows) m += static_cast<int>(s.lam_box.size() + s.lam_gen.size());
  return m;
}

std::vector<double> AltroSolver::multipliers() const {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(multiplier_count()));
  for (const StageRows& s : workspace_.rows) {
    out.insert(out.end(), s.lam_box.begin(), s.lam_box.end());
    out.insert(out.end(), s.lam_gen.begin(), s.lam_gen.end());
  }
  return out;
}

Eigen::VectorXd AltroSolver::stage_multipliers(int k) const {
  const StageRows& s = rows(k);
  const Eigen::Index slack = slack_count() > 0 ? s.lam_slack.size() : 0;
  Eigen::VectorXd out(s.lam_box.size() + slack + s.lam_gen.size());
  out << s.lam_box, s.lam_slack.head(slack), s.lam_gen;
  return out;
}

core::Trajectory AltroSolver::trajectory() const {
  core::Trajectory t;
  t.t = transcription::knot_times(problem_.ocp());
  t.x = iterate().x;
  t.u = inputs();
  return t;
}

double AltroSolver::max_slack() const {
  const Iterate& it = iterate();
  double smax = 0.0;
  for (int k = 0; k < problem_.horizon(); ++k) smax = std::max(smax, it.w.col(k).segment(problem_.nu(), slack_count()).cwiseAbs().maxCoeff());
  return smax;
}

bool AltroSolver::drop_slacks() {
  // Closed-loop rollout of the inputs with the last gains' state feedback, slacks
  // zero, into the feasible phase's iterate.
  const int nu = problem_.nu();
  const Iterate& from = iterate();
  Iterate& to = workspace_.phase(false).iterate;
  to.x.col(0) = from.x.col(0);  // x_0's free components as the infeasible phase left them
  to.w = from.w.topRows(nu);
  for (int k = 0; k < problem_.horizon(); ++k) {
    problem_.tangent().minus(to.x.col(k), from.x.col(k), workspace_.dx);
    to.w.col(k).noalias() += factors(k).k.topRows(nu) * workspace_.dx;
    const Eigen::VectorXd& phi = functions_.step(k, to.x.col(k), to.w.col(k));
    to.x.col(k + 1) = phi;
    if (!phi.allFinite()) return false;
  }
  to.x_trial = to.x;
  to.w_trial = to.w;
  enter_phase(false);
  return true;
}

// --- The AL loop, the projection, the solve ---------------------------------------

double AltroSolver::ilqr(double tolerance, bool relative, AltroResult& result, double& gradient, bool& failed) {
  // One iLQR solve with lambda and mu fixed.  Returns the final AL.
  failed = false;
  double rho = 0.0, drho = 1.0;
  const double phi = options_.regularization_scaling;
  auto raise_regularization = [&] {  // false beyond regularization_max
    drho = std::max(drho * phi, phi);
    rho = std::max(rho * drho, options_.regularization_min);
    return rho <= options_.regularization_max;
  };
  auto fail = [&](core::StatusCode code, const char* why) {
    failed = true;
    result.status = code;
    result.message = why;
  };
  double j = augmented_lagrangian();
  for (int it = 0; it < options_.max_iterations_inner; ++it) {
    if (result.ilqr_iterations >= options_.max_iterations_total || out_of_time()) return j;
    if (!expand()) {
      fail(core::StatusCode::nan_detected, "non-finite expansion (model or cost derivatives)");
      return j;
    }
    while (!backward_pass(rho)) {
      if (!raise_regularization()) {
        fail(core::StatusCode::no_progress, "backward pass: Q_uu not positive definite at the largest regularization");
        return j;
      }
    }
    ++result.ilqr_iterations;
    gradient = gradient_measure();
    if (-expected_change(1.0) <= 0.0 || gradient < options_.gradient_tolerance) {
      // No descent predicted: converged for these multipliers.
      record(result, j, constraint_violation(), gradient, 0, 0.0);
      return j;
    }
    double j_new = kInf, alpha = 1.0;
    int trials = 0;
    if (line_search(j, j_new, alpha, trials)) {
      accept_trial();
      const double dj = j - j_new;
      j = j_new;
      drho = std::min(drho / phi, 1.0 / phi);
      rho = rho * drho > options_.regularization_min ? rho * drho : 0.0;
      record(result, j, constraint_violation(), gradient, trials + 1, alpha);
      const double scale = relative ? std::max(1.0, std::abs(j)) : 1.0;
      if (dj < tolerance * scale) return j;
    } else {
      refresh_constraints();
      const bool regularizable = raise_regularization();
      record(result, j, constraint_violation(), gradient, trials, 0.0);
      if (!regularizable) {
        fail(core::StatusCode::no_progress, "line search failed at the largest regularization");
        return j;
      }
    }
  }
  return j;
}

bool AltroSolver::line_search(double j, double& j_new, double& alpha, int& trials) {
  for (trials = 0, alpha = 1.0; trials < options_.max_line_search; ++trials, alpha *= 0.5) {
    j_new = rollout(alpha);
    const double ratio = (j - j_new) / -expected_change(alpha);
    if (std::isfinite(j_new) && ratio > options_.line_search_lower && ratio < options_.line_search_upper) return true;
  }
  return false;
}

AltroSolver::AlEnd AltroSolver::run_al(double target, AltroResult& result, double& c, double& gradient) {
  bool failed = false;
  while (result.outer_iterations < options_.max_iterations_outer) {
    ++result.outer_iterations;
    const bool slack = slack_count() > 0;
    const bool tight = !slack && c <= 10.0 * target;
    ilqr(tight ? options_.cost_tolerance : options_.cost_tolerance_intermediate, !tight, result, gradient, failed);
    if (slack) ++result.infeasible_iterations;
    if (failed) return AlEnd::failed;
    refresh_constraints();
    c = constraint_violation();
    if (slack) {
      if (max_slack() <= options_.slack_tolerance) {
        if (!drop_slacks()) {
          result.status = core::StatusCode::nan_detected;
          result.message = "the rollout that drops the slacks is not finite";
          return AlEnd::failed;
        }
        refresh_constraints();
        c = constraint_violation();
        continue;  // same multipliers and penalties, now without slacks
      }
    } else if (c <= target) {
      return AlEnd::converged;
    }
    if (result.ilqr_iterations >= options_.max_iterations_total || out_of_time()) return AlEnd::iterations;
    if ((slack ? mu_slack_ : mu_) >= options_.penalty_max) return AlEnd::penalty_limit;
    update_multipliers();
    // The infeasible phase raises the slacks' penalty only: the constraints' own
    // schedule starts once the dynamics hold, so that it is not spent before.
    grow_penalties(options_.penalty_per_row ? target : -1.0);
  }
  return AlEnd::iterations;
}

bool AltroSolver::try_projection(AltroResult& result, std::string& note) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!projection_) projection_ = std::make_unique<ActiveSetProjection>();
  Iterate& it = iterate();
  const Eigen::MatrixXd x_backup = it.x, w_backup = it.w;
  // Soft rows that give way (multiplier at its cap) are held where they are: the
  // projection treats them as hard rows shifted by their accepted violation.
  refresh_constraints();
  soft_shifts(projection_shifts_);
  const ProjectionResult p =
      projection_->project({functions_, it.x, it.w, options_.verbose, &projection_shifts_},
                           options_.constraint_tolerance, options_.max_projection_iterations);
  result.projection_iterations += p.iterations;
  result.time_projection_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (p.ok) return true;
  // A degenerate active set: back to the AL iterate.
  note += "; projection failed (" + p.message + ")";
  it.x = x_backup;
  it.w = w_backup;
  refresh_constraints();
  return false;
}

bool AltroSolver::project_with_fallback(AlEnd& end, AltroResult& result, double& c, double& gradient,
                                        std::string& note) {
  const double tol = options_.constraint_tolerance;
  bool projected = try_projection(result, note);
  // A failed projection: the AL continues to a tenth of its c_max and the
  // projection tries again from there, until the AL alone reaches the tolerance.
  while (!projected && end == AlEnd::converged && c > tol) {
    note += ", AL continued";
    if (mu_ < options_.penalty_max) {
      update_multipliers();
      grow_penalties(options_.penalty_per_row ? tol : -1.0);
    }
    end = run_al(std::max(tol, 0.1 * c), result, c, gradient);
    if (end != AlEnd::failed && c > tol && c <= kProjectionReach) projected = try_projection(result, note);
  }
  return projected;
}

AltroResult AltroSolver::solve() {
  start_ = std::chrono::steady_clock::now();
  AltroResult result;
  if (!iterate().x.allFinite() || !iterate().w.allFinite()) {
    result.status = core::StatusCode::nan_detected;
    result.message = "the starting trajectory is not finite";
    return result;
  }
  // Projection on: the AL stage runs to projection_switch, then the projection
  // polishes to constraint_tolerance.  If the projection fails, the AL continues to
  // constraint_tolerance; when the AL ends at a limit, the projection gets a last try.
  const double tol = options_.constraint_tolerance;
  const bool project = options_.projection;
  double c = kInf, gradient = 0.0;
  std::string note;
  AlEnd end = run_al(project ? std::max(options_.projection_switch, tol) : tol, result, c, gradient);
  const bool projected = end != AlEnd::failed && project && slack_count() == 0 && c > tol && c <= kProjectionReach &&
                         project_with_fallback(end, result, c, gradient, note);
  result.time_ilqr_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() - result.time_projection_s;
  refresh_constraints();
  // c_max: the hard rows and the defects; the soft rows' accepted violation is max_slack,
  // and the cost includes their price (both from the trajectory, as core::Ocp has them).
  const core::Ocp::SoftViolation soft = problem_.ocp().soft_violation(iterate().x, inputs());
  result.c_max = std::max(hard_violation(), max_defect());
  result.max_slack = soft.max;
  result.cost = problem_.ocp().cost(iterate().x, inputs()) + soft.penalty;
  result.penalty = mu_;
  result.gradient = gradient;
  if (!std::isfinite(result.cost) || !std::isfinite(result.c_max)) {
    result.status = core::StatusCode::nan_detected;
    result.message = "non-finite cost or constraint values";
    return result;
  }
  if (end != AlEnd::failed) conclude(result, end, projected, note);
  return result;
}

void AltroSolver::conclude(AltroResult& result, AlEnd end, bool projected, const std::string& note) const {
  const double tol = options_.constraint_tolerance;
  const std::string where = " with c_max " + core::format_number(result.c_max) + note;
  if (slack_count() > 0) {
    result.status = core::StatusCode::locally_infeasible;
    result.message = "the slack inputs of the infeasible start did not vanish" + where;
  } else if (result.c_max <= tol && (projected || end == AlEnd::converged)) {
    result.status = core::StatusCode::success;
    result.message = "c_max " + core::format_number(result.c_max) + " <= constraint_tolerance" + note;
  } else if (end == AlEnd::penalty_limit) {
    result.status = core::StatusCode::locally_infeasible;
    result.message = "penalty limit " + core::format_number(options_.penalty_max) + " reached" + where;
  } else if (out_of_time()) {
    result.status = core::StatusCode::timeout;
    result.message = "max_time_s reached" + where;
  } else {
    result.status = core::StatusCode::max_iterations;
    result.message = "iteration limit reached (" + std::to_string(result.outer_iterations) + " AL, " +
                     std::to_string(result.ilqr_iterations) + " iLQR)" + where;
  }
}

}  // namespace ocplab::backends::altro
