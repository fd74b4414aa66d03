#include "backends/altro/altro_solver.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "backends/altro/projection.hpp"
#include "backends/transcription/transcription.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::altro {
namespace {

std::size_t idx(int k) { return static_cast<std::size_t>(k); }
constexpr double kInf = std::numeric_limits<double>::infinity();
/// The projection is tried from AL iterates with c_max up to this (a Newton method
/// needs a nearby feasible point).
constexpr double kProjectionReach = 1e-2;

/// The PHR augmented-Lagrangian term of one row and its multiplier-like
/// coefficient lambda + mu c (0 for an inactive inequality).
struct AlTerm {
  double value = 0.0;
  double coefficient = 0.0;  // d(term)/dc
  bool active = false;       // the mu c^2 curvature applies
};
AlTerm al_term(double c, double lambda, double mu, bool equality) {
  const double t = lambda + mu * c;
  if (equality) return {lambda * c + 0.5 * mu * c * c, t, true};
  if (t > 0.0) return {(t * t - lambda * lambda) / (2.0 * mu), t, true};
  return {-lambda * lambda / (2.0 * mu), 0.0, false};
}
double violation(double c, bool equality) { return equality ? std::abs(c) : std::max(0.0, c); }

}  // namespace

bool AltroOptions::is_valid(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error) *error = what;
    return false;
  };
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (max_iterations_inner < 1) return fail("max_iterations_inner: must be >= 1");
  if (max_iterations_outer < 1) return fail("max_iterations_outer: must be >= 1");
  if (max_iterations_total < 1) return fail("max_iterations_total: must be >= 1");
  if (!positive(constraint_tolerance)) return fail("constraint_tolerance: must be positive");
  if (!positive(cost_tolerance)) return fail("cost_tolerance: must be positive");
  if (!positive(cost_tolerance_intermediate)) return fail("cost_tolerance_intermediate: must be positive");
  if (!positive(gradient_tolerance)) return fail("gradient_tolerance: must be positive");
  if (!positive(penalty_initial)) return fail("penalty_initial: must be positive");
  if (!(penalty_scaling > 1.0) || !std::isfinite(penalty_scaling)) return fail("penalty_scaling: must be > 1");
  if (!(penalty_max >= penalty_initial) || !std::isfinite(penalty_max))
    return fail("penalty_max: must be >= penalty_initial and finite");
  if (!positive(projection_switch)) return fail("projection_switch: must be positive");
  if (max_projection_iterations < 1) return fail("max_projection_iterations: must be >= 1");
  if (!positive(slack_weight)) return fail("slack_weight: must be positive");
  if (!positive(slack_tolerance)) return fail("slack_tolerance: must be positive");
  if (!positive(regularization_min) || !(regularization_max > regularization_min))
    return fail("regularization_min/max: need 0 < min < max");
  if (!(regularization_scaling > 1.0)) return fail("regularization_scaling: must be > 1");
  if (max_line_search < 1) return fail("max_line_search: must be >= 1");
  if (!(line_search_lower >= 0.0 && line_search_upper > line_search_lower))
    return fail("line_search_lower/upper: need 0 <= lower < upper");
  if (!(max_time_s >= 0.0)) return fail("max_time_s: must be >= 0");
  std::string sub;
  if (!rk4.is_valid(&sub)) return fail("rk4." + sub);
  return true;
}

std::string AltroSolver::unsupported(const core::Ocp& ocp) {
  const core::TangentSpace t(ocp.model());
  for (int i = 0; i < ocp.nx(); ++i) {
    if (t.is_quaternion_component(i) && (std::isfinite(ocp.state_lower()[i]) || std::isfinite(ocp.state_upper()[i])))
      return "bounds on quaternion component " + ocp.model().state_names()[idx(i)] + " are not supported by altro";
  }
  if (ocp.has_goal()) {
    // A partial goal on a quaternion has no tangent-space form.
    for (const core::StateGroup& g : ocp.model().state_groups()) {
      if (g.kind != core::GroupKind::quaternion) continue;
      int set = 0;
      for (int i = 0; i < g.size; ++i) set += ocp.goal_mask()[idx(g.offset + i)] ? 1 : 0;
      if (set != 0 && set != g.size) return "a goal on part of quaternion " + g.name + " is not supported by altro";
    }
  }
  return "";
}

AltroSolver::AltroSolver(const core::Ocp& ocp, const AltroOptions& options)
    : ocp_(ocp),
      options_(options),
      tangent_(ocp.model()),
      rk4_(ocp.model(), options.rk4),
      terms_(ocp),
      n_(ocp.horizon()),
      nx_(ocp.nx()),
      ndx_(tangent_.ndx()),
      nu_(ocp.nu()),
      nw_(ocp.nu()) {
  std::string error;
  if (!options.is_valid(&error)) throw core::ValidationError("altro", error);
  if (const std::string why = unsupported(ocp); !why.empty()) throw core::ValidationError("altro", why);
  auto make_terms = [&](const std::vector<core::CostTerm>& costs, std::vector<CostTerm>& out) {
    for (const core::CostTerm& c : costs) {
      CostTerm t;
      const int m = c.residual->size();
      t.cost = &c;
      t.r = Eigen::VectorXd::Zero(m);
      t.jx = Eigen::MatrixXd::Zero(m, nx_);
      t.ju = Eigen::MatrixXd::Zero(m, nu_);
      t.jxt = t.wjxt = Eigen::MatrixXd::Zero(m, ndx_);
      t.wr = Eigen::VectorXd::Zero(m);
      t.wju = Eigen::MatrixXd::Zero(m, nu_);
      out.push_back(std::move(t));
    }
  };
  make_terms(ocp.stage_costs(), stage_terms_);
  make_terms(ocp.terminal_costs(), terminal_terms_);
  gen_rows_.assign(idx(n_ + 1), 0);
  for (int k = 0; k <= n_; ++k)
    for (const core::PathConstraint& c : ocp.path_constraints())
      if (c.stages.contains(k, n_)) gen_rows_[idx(k)] += c.function->size();
  gen_rows_[idx(n_)] += terms_.goal_rows();
  const int max_rows = *std::max_element(gen_rows_.begin(), gen_rows_.end());
  jgx_ = Eigen::MatrixXd::Zero(std::max(max_rows, 1), nx_);
  jgu_ = Eigen::MatrixXd::Zero(std::max(max_rows, 1), nu_);
  gbuf_ = Eigen::VectorXd::Zero(std::max(max_rows, 1));
  phi_ = Eigen::VectorXd::Zero(nx_);
  fx_ = Eigen::MatrixXd::Zero(nx_, nx_);
  fu_ = Eigen::MatrixXd::Zero(nx_, nu_);
  tmp_x_ = Eigen::MatrixXd::Zero(nx_, ndx_);
  stages_.resize(idx(n_ + 1));
  set_slack_mode(false);
  x_ = ocp.initial_state().replicate(1, n_ + 1);
  x_trial_ = x_;
}

AltroSolver::~AltroSolver() = default;

void AltroSolver::set_slack_mode(bool on) {
  ns_ = on ? ndx_ : 0;
  nw_ = nu_ + ns_;
  const int nz = ndx_ + nw_;
  dx_ = Eigen::VectorXd::Zero(ndx_);
  zero_w_ = Eigen::VectorXd::Zero(nw_);
  vx_ = qx_ = Eigen::VectorXd::Zero(ndx_);
  qu_ = tmp_w_ = Eigen::VectorXd::Zero(nw_);
  vxx_ = qxx_ = atv_ = Eigen::MatrixXd::Zero(ndx_, ndx_);
  quu_ = quu_reg_ = Eigen::MatrixXd::Zero(nw_, nw_);
  qux_ = btv_ = Eigen::MatrixXd::Zero(nw_, ndx_);
  llt_ = Eigen::LLT<Eigen::MatrixXd>(nw_);
  // Keep the multipliers of the non-slack rows (slack rows are the last box rows).
  std::vector<Eigen::VectorXd> kept(idx(n_ + 1));
  for (int k = 0; k <= n_; ++k) kept[idx(k)] = stages_[idx(k)].lam_box;
  build_constraint_lists();
  for (int k = 0; k <= n_; ++k) {
    Stage& s = stages_[idx(k)];
    s.e.hzz = Eigen::MatrixXd::Zero(nz, nz);
    s.e.gz = Eigen::VectorXd::Zero(nz);
    s.e.a = Eigen::MatrixXd::Zero(ndx_, ndx_);
    s.e.b = Eigen::MatrixXd::Zero(ndx_, nw_);
    s.k = Eigen::MatrixXd::Zero(nw_, ndx_);
    s.d = Eigen::VectorXd::Zero(nw_);
    const int nb = static_cast<int>(boxes(k).size());
    s.lam_box = Eigen::VectorXd::Zero(nb);
    const Eigen::VectorXd& old = kept[idx(k)];
    const int keep = std::min<int>(nb, static_cast<int>(old.size()));
    for (int i = 0; i < keep; ++i) {
      if (boxes(k)[idx(i)].var < nx_ + nu_) s.lam_box[i] = old[i];
    }
    const Eigen::VectorXd old_mu = s.mu_box;
    s.mu_box = Eigen::VectorXd::Constant(nb, mu_slack_);
    for (int i = 0; i < std::min<int>(nb, static_cast<int>(old_mu.size())); ++i) {
      if (boxes(k)[idx(i)].var < nx_ + nu_) s.mu_box[i] = old_mu[i];
    }
    for (int i = 0; i < nb; ++i) {
      if (i >= old_mu.size() && boxes(k)[idx(i)].var < nx_ + nu_) s.mu_box[i] = mu_;
    }
    if (s.mu_gen.size() != general_rows(k)) s.mu_gen = Eigen::VectorXd::Constant(general_rows(k), mu_);
    s.c_box = Eigen::VectorXd::Zero(nb);
    if (s.lam_gen.size() != general_rows(k)) s.lam_gen = Eigen::VectorXd::Zero(general_rows(k));
    s.c_gen = Eigen::VectorXd::Zero(general_rows(k));
    s.jac_gen = Eigen::MatrixXd::Zero(general_rows(k), nz);
  }
  // Inputs keep their values; slack rows start at zero.
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(nw_, n_ + 1);
  if (w_.size() > 0) w.topRows(nu_) = w_.topRows(nu_);
  w_ = w;
  w_trial_ = w_;
}

void AltroSolver::build_constraint_lists() {
  boxes_first_.clear();
  boxes_mid_.clear();
  boxes_last_.clear();
  auto add_bounds = [&](std::vector<Box>& list, int var, int z, double lo, double hi) {
    if (std::isfinite(lo)) list.push_back({var, z, lo, -1.0, false});
    if (std::isfinite(hi)) list.push_back({var, z, hi, 1.0, false});
  };
  for (int i = 0; i < nx_; ++i) {
    const int j = tangent_.tangent_index(i);
    if (j < 0) continue;
    add_bounds(boxes_mid_, i, j, ocp_.state_lower()[i], ocp_.state_upper()[i]);
    add_bounds(boxes_last_, i, j, ocp_.state_lower()[i], ocp_.state_upper()[i]);
  }
  for (int i = 0; i < nx_; ++i) {
    if (terms_.fixed_by_goal(i)) boxes_last_.push_back({i, tangent_.tangent_index(i), ocp_.goal()[i], 1.0, true});
  }
  for (int i = 0; i < nu_; ++i) {
    add_bounds(boxes_first_, nx_ + i, ndx_ + i, ocp_.input_lower()[i], ocp_.input_upper()[i]);
    add_bounds(boxes_mid_, nx_ + i, ndx_ + i, ocp_.input_lower()[i], ocp_.input_upper()[i]);
  }
  for (int j = 0; j < ns_; ++j) {
    boxes_first_.push_back({nx_ + nu_ + j, ndx_ + nu_ + j, 0.0, 1.0, true});
    boxes_mid_.push_back({nx_ + nu_ + j, ndx_ + nu_ + j, 0.0, 1.0, true});
  }
}

const std::vector<AltroSolver::Box>& AltroSolver::boxes(int k) const {
  return k == 0 ? boxes_first_ : (k == n_ ? boxes_last_ : boxes_mid_);
}

bool AltroSolver::general_equality(int k, int row) const {
  return k == n_ && row >= general_rows(k) - terms_.goal_rows();
}

void AltroSolver::general_constraints(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                      const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> c,
                                      Eigen::MatrixXd* jac) {
  const int rows = general_rows(k);
  if (rows == 0) return;
  const bool last = k == n_;
  const Eigen::Ref<const Eigen::VectorXd> u =
      last ? Eigen::Ref<const Eigen::VectorXd>(zero_w_.head(nu_)) : Eigen::Ref<const Eigen::VectorXd>(w.head(nu_));
  const std::span<const double> data = ocp_.stage_data(k);
  int row = 0;
  for (const core::PathConstraint& pc : ocp_.path_constraints()) {
    if (!pc.stages.contains(k, n_)) continue;
    const int m = pc.function->size();
    if (jac) {
      pc.function->jacobian(x, u, data, c.segment(row, m), jgx_.middleRows(row, m), jgu_.middleRows(row, m));
    } else {
      pc.function->evaluate(x, u, data, c.segment(row, m));
    }
    row += m;
  }
  const int goal = last ? terms_.goal_rows() : 0;
  if (goal > 0) {
    terms_.goal_constraints(x, c.segment(row, goal));
    if (jac) {
      terms_.goal_jacobian(x, jgx_.middleRows(row, goal));
      jgu_.middleRows(row, goal).setZero();
    }
  }
  if (jac) {
    jac->setZero();
    tangent_.right_basis(jgx_.topRows(rows), x, jac->leftCols(ndx_));
    if (!last) jac->middleCols(ndx_, nu_) = jgu_.topRows(rows);
  }
}

double AltroSolver::stage_cost(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                               const Eigen::Ref<const Eigen::VectorXd>& w) {
  const bool last = k == n_;
  const Eigen::Ref<const Eigen::VectorXd> u =
      last ? Eigen::Ref<const Eigen::VectorXd>(zero_w_.head(nu_)) : Eigen::Ref<const Eigen::VectorXd>(w.head(nu_));
  const std::span<const double> data = ocp_.stage_data(k);
  double j = 0.0;
  for (CostTerm& t : last ? terminal_terms_ : stage_terms_) {
    t.cost->residual->evaluate(x, u, data, t.r);
    j += t.r.dot(t.cost->weights.cwiseProduct(t.r));
  }
  if (!last && ns_ > 0) j += 0.5 * options_.slack_weight * w.tail(ns_).squaredNorm();
  return j;
}

void AltroSolver::cost_expansion(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                 const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> h,
                                 Eigen::Ref<Eigen::VectorXd> g) {
  // Gauss-Newton: h = 2 sum J^T W J, g = 2 sum J^T W r, state columns in the tangent space.
  const bool last = k == n_;
  const Eigen::Ref<const Eigen::VectorXd> u =
      last ? Eigen::Ref<const Eigen::VectorXd>(zero_w_.head(nu_)) : Eigen::Ref<const Eigen::VectorXd>(w.head(nu_));
  const std::span<const double> data = ocp_.stage_data(k);
  h.setZero();
  g.setZero();
  for (CostTerm& t : last ? terminal_terms_ : stage_terms_) {
    t.cost->residual->jacobian(x, u, data, t.r, t.jx, t.ju);
    tangent_.right_basis(t.jx, x, t.jxt);
    const auto w2 = (2.0 * t.cost->weights).asDiagonal();
    t.wr.noalias() = w2 * t.r;
    t.wjxt.noalias() = w2 * t.jxt;
    g.head(ndx_).noalias() += t.jxt.transpose() * t.wr;
    h.topLeftCorner(ndx_, ndx_).noalias() += t.jxt.transpose().lazyProduct(t.wjxt);
    if (!last) {
      t.wju.noalias() = w2 * t.ju;
      g.segment(ndx_, nu_).noalias() += t.ju.transpose() * t.wr;
      h.block(ndx_, ndx_, nu_, nu_).noalias() += t.ju.transpose().lazyProduct(t.wju);
      h.block(ndx_, 0, nu_, ndx_).noalias() += t.ju.transpose().lazyProduct(t.wjxt);
    }
  }
  if (!last) {
    h.topRightCorner(ndx_, nu_) = h.block(ndx_, 0, nu_, ndx_).transpose();
    if (ns_ > 0) {
      g.tail(ns_) = options_.slack_weight * w.tail(ns_);
      h.bottomRightCorner(ns_, ns_).diagonal().array() += options_.slack_weight;
    }
  }
}

void AltroSolver::dynamics(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w,
                           Eigen::Ref<Eigen::VectorXd> x_next) {
  rk4_.step(x, w.head(nu_), ocp_.parameters(), ocp_.time_steps()[idx(k)], phi_);
  if (ns_ > 0) {
    tangent_.plus(phi_, w.tail(ns_), x_next);
  } else {
    x_next = phi_;
  }
}

double AltroSolver::stage_lagrangian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& w) {
  Stage& s = stages_[idx(k)];
  double j = stage_cost(k, x, w);
  const std::vector<Box>& list = boxes(k);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const Box& b = list[i];
    const double v = b.var < nx_ ? x[b.var] : w[b.var - nx_];
    const double c = b.sign * (v - b.bound);
    s.c_box[static_cast<Eigen::Index>(i)] = c;
    j += al_term(c, s.lam_box[static_cast<Eigen::Index>(i)], s.mu_box[static_cast<Eigen::Index>(i)], b.equality).value;
  }
  const int rows = general_rows(k);
  if (rows > 0) {
    general_constraints(k, x, w, s.c_gen, nullptr);
    for (int i = 0; i < rows; ++i) j += al_term(s.c_gen[i], s.lam_gen[i], s.mu_gen[i], general_equality(k, i)).value;
  }
  return j;
}

double AltroSolver::augmented_lagrangian() {
  double j = 0.0;
  for (int k = 0; k <= n_; ++k) j += stage_lagrangian(k, x_.col(k), w_.col(k));
  return j;
}

void AltroSolver::refresh_constraints(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w) {
  for (int k = 0; k <= n_; ++k) stage_lagrangian(k, x.col(k), w.col(k));
}

bool AltroSolver::expand() {
  const std::span<const double> p = ocp_.parameters();
  bool finite = true;
  for (int k = 0; k <= n_; ++k) {
    Stage& s = stages_[idx(k)];
    const auto x = x_.col(k);
    const auto w = w_.col(k);
    cost_expansion(k, x, w, s.e.hzz, s.e.gz);
    const std::vector<Box>& list = boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const Box& b = list[i];
      const double v = b.var < nx_ ? x[b.var] : w[b.var - nx_];
      const double c = b.sign * (v - b.bound);
      const auto ii = static_cast<Eigen::Index>(i);
      s.c_box[ii] = c;
      const AlTerm t = al_term(c, s.lam_box[ii], s.mu_box[ii], b.equality);
      if (!t.active) continue;
      s.e.gz[b.z] += t.coefficient * b.sign;
      s.e.hzz(b.z, b.z) += s.mu_box[ii];
    }
    const int rows = general_rows(k);
    if (rows > 0) {
      general_constraints(k, x, w, s.c_gen, &s.jac_gen);
      for (int i = 0; i < rows; ++i) {
        const AlTerm t = al_term(s.c_gen[i], s.lam_gen[i], s.mu_gen[i], general_equality(k, i));
        if (!t.active) continue;
        const auto a = s.jac_gen.row(i);
        s.e.gz.noalias() += t.coefficient * a.transpose();
        s.e.hzz.noalias() += s.mu_gen[i] * a.transpose() * a;
      }
    }
    if (k < n_) {
      // A = E+(phi) Fx E(x_k), B = [E+(phi) Fu, I (slacks)].
      rk4_.step_with_sensitivities(x, w.head(nu_), p, ocp_.time_steps()[idx(k)], phi_, fx_, fu_);
      tangent_.right_basis(fx_, x, tmp_x_);
      tangent_.left_pseudo_inverse(tmp_x_, phi_, s.e.a);
      tangent_.left_pseudo_inverse(fu_, phi_, s.e.b.leftCols(nu_));
      if (ns_ > 0) s.e.b.rightCols(ns_).setIdentity();
      finite = finite && s.e.a.allFinite() && s.e.b.allFinite();
    }
    finite = finite && s.e.hzz.allFinite() && s.e.gz.allFinite();
  }
  return finite;
}

bool AltroSolver::backward_pass(double rho) {
  dv1_ = dv2_ = 0.0;
  const Stage& last = stages_[idx(n_)];
  vxx_ = last.e.hzz.topLeftCorner(ndx_, ndx_);
  vx_ = last.e.gz.head(ndx_);
  for (int k = n_ - 1; k >= 0; --k) {
    Stage& s = stages_[idx(k)];
    const Eigen::MatrixXd& a = s.e.a;
    const Eigen::MatrixXd& b = s.e.b;
    qx_ = s.e.gz.head(ndx_);
    qx_.noalias() += a.transpose() * vx_;
    qu_ = s.e.gz.tail(nw_);
    qu_.noalias() += b.transpose() * vx_;
    atv_.noalias() = a.transpose().lazyProduct(vxx_);
    btv_.noalias() = b.transpose().lazyProduct(vxx_);
    qxx_ = s.e.hzz.topLeftCorner(ndx_, ndx_);
    qxx_.noalias() += atv_.lazyProduct(a);
    quu_ = s.e.hzz.bottomRightCorner(nw_, nw_);
    quu_.noalias() += btv_.lazyProduct(b);
    qux_ = s.e.hzz.bottomLeftCorner(nw_, ndx_);
    qux_.noalias() += btv_.lazyProduct(a);
    quu_reg_ = quu_;
    quu_reg_.diagonal().array() += rho;
    llt_.compute(quu_reg_);
    if (llt_.info() != Eigen::Success) return false;
    s.k = -qux_;
    llt_.solveInPlace(s.k);
    s.d = -qu_;
    llt_.solveInPlace(s.d);
    // V = Q + K^T Quu K + K^T Qux + Qux^T K (and the linear terms alike).
    tmp_w_.noalias() = quu_ * s.d;
    vx_ = qx_;
    vx_.noalias() += s.k.transpose() * tmp_w_;
    vx_.noalias() += s.k.transpose() * qu_;
    vx_.noalias() += qux_.transpose() * s.d;
    btv_.noalias() = quu_.lazyProduct(s.k);  // reuse: Quu K
    vxx_ = qxx_;
    vxx_.noalias() += s.k.transpose().lazyProduct(btv_);
    vxx_.noalias() += s.k.transpose().lazyProduct(qux_);
    vxx_.noalias() += qux_.transpose().lazyProduct(s.k);
    for (int i = 0; i < ndx_; ++i) {
      for (int j = 0; j < i; ++j) vxx_(i, j) = vxx_(j, i) = 0.5 * (vxx_(i, j) + vxx_(j, i));
    }
    dv1_ += s.d.dot(qu_);
    dv2_ += 0.5 * s.d.dot(tmp_w_);
  }
  return vxx_.allFinite() && vx_.allFinite();
}

double AltroSolver::rollout(double alpha) {
  x_trial_.col(0) = ocp_.initial_state();
  for (int k = 0; k < n_; ++k) {
    const Stage& s = stages_[idx(k)];
    tangent_.minus(x_trial_.col(k), x_.col(k), dx_);
    auto wt = w_trial_.col(k);
    wt = w_.col(k) + alpha * s.d;
    wt.noalias() += s.k * dx_;
    dynamics(k, x_trial_.col(k), wt, x_trial_.col(k + 1));
    if (!x_trial_.col(k + 1).allFinite() || x_trial_.col(k + 1).cwiseAbs().maxCoeff() > 1e8) return kInf;
  }
  double j = 0.0;
  for (int k = 0; k <= n_; ++k) j += stage_lagrangian(k, x_trial_.col(k), w_trial_.col(k));
  return std::isfinite(j) ? j : kInf;
}

void AltroSolver::accept_trial() {
  x_.swap(x_trial_);
  w_.swap(w_trial_);
}

void AltroSolver::update_multipliers() {
  for (int k = 0; k <= n_; ++k) {
    Stage& s = stages_[idx(k)];
    const std::vector<Box>& list = boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      const double t = s.lam_box[ii] + s.mu_box[ii] * s.c_box[ii];
      s.lam_box[ii] = list[i].equality ? t : std::max(0.0, t);
    }
    for (int i = 0; i < general_rows(k); ++i) {
      const double t = s.lam_gen[i] + s.mu_gen[i] * s.c_gen[i];
      s.lam_gen[i] = general_equality(k, i) ? t : std::max(0.0, t);
    }
  }
}

void AltroSolver::set_penalty(double mu) {
  mu_ = mu_slack_ = mu;
  for (Stage& s : stages_) {
    s.mu_box.setConstant(mu);
    s.mu_gen.setConstant(mu);
  }
}

void AltroSolver::grow_penalties(double threshold) {
  const double phi = options_.penalty_scaling, cap = options_.penalty_max;
  const bool slack = ns_ > 0;
  double largest = 0.0;
  for (int k = 0; k <= n_; ++k) {
    Stage& s = stages_[idx(k)];
    const std::vector<Box>& list = boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i) {
      const auto ii = static_cast<Eigen::Index>(i);
      const bool slack_row = list[i].var >= nx_ + nu_;
      if (slack_row) {
        s.mu_box[ii] = std::min(s.mu_box[ii] * phi, cap);
      } else {
        if (!slack && violation(s.c_box[ii], list[i].equality) > threshold) s.mu_box[ii] = std::min(s.mu_box[ii] * phi, cap);
        largest = std::max(largest, s.mu_box[ii]);
      }
    }
    for (int i = 0; i < general_rows(k); ++i) {
      if (!slack && violation(s.c_gen[i], general_equality(k, i)) > threshold) s.mu_gen[i] = std::min(s.mu_gen[i] * phi, cap);
      largest = std::max(largest, s.mu_gen[i]);
    }
  }
  if (slack) mu_slack_ = std::min(mu_slack_ * phi, cap);
  mu_ = largest;
}

double AltroSolver::constraint_violation() {
  double v = 0.0;
  for (int k = 0; k <= n_; ++k) {
    const Stage& s = stages_[idx(k)];
    const std::vector<Box>& list = boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i)
      v = std::max(v, violation(s.c_box[static_cast<Eigen::Index>(i)], list[i].equality));
    for (int i = 0; i < general_rows(k); ++i) v = std::max(v, violation(s.c_gen[i], general_equality(k, i)));
  }
  return std::isfinite(v) ? v : kInf;
}

double AltroSolver::max_defect() {
  tangent_.minus(x_.col(0), ocp_.initial_state(), dx_);
  double d = dx_.cwiseAbs().maxCoeff();
  for (int k = 0; k < n_; ++k) {
    rk4_.step(x_.col(k), w_.col(k).head(nu_), ocp_.parameters(), ocp_.time_steps()[idx(k)], phi_);
    tangent_.minus(phi_, x_.col(k + 1), dx_);
    d = std::max(d, dx_.cwiseAbs().maxCoeff());
  }
  return std::isfinite(d) ? d : kInf;
}

double AltroSolver::gradient_measure() const {
  double g = 0.0;
  for (int k = 0; k < n_; ++k) {
    const Stage& s = stages_[idx(k)];
    g += (s.d.array().abs() / (w_.col(k).array().abs() + 1.0)).maxCoeff();
  }
  return g / n_;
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
                ns_ > 0 ? "infeasible" : "          ", objective, viol, gradient, mu_, alpha, trials);
  }
  if (options_.progress) options_.progress(r);
  result.log.push_back(r);
}

void AltroSolver::initialize(const core::Trajectory& guess) {
  if (guess.x.rows() != nx_ || guess.x.cols() != n_ + 1)
    throw core::ValidationError("guess.x", "expected " + std::to_string(nx_) + " x " + std::to_string(n_ + 1));
  if (guess.u.rows() != nu_ || guess.u.cols() < n_)
    throw core::ValidationError("guess.u", "expected " + std::to_string(nu_) + " x " + std::to_string(n_));
  if (!guess.x.allFinite() || !guess.u.allFinite()) throw core::ValidationError("guess", "non-finite entries");
  for (Stage& s : stages_) {
    s.lam_box.setZero();
    s.lam_gen.setZero();
  }
  const bool slacks = options_.infeasible_start == AltroOptions::InfeasibleStart::yes ||
                      (options_.infeasible_start == AltroOptions::InfeasibleStart::automatic &&
                       !ocp_.path_constraints().empty());
  set_slack_mode(slacks);
  set_penalty(options_.penalty_initial);
  w_.setZero();
  w_.topLeftCorner(nu_, n_) = guess.u.leftCols(n_);
  if (ns_ > 0) {
    x_ = guess.x;
    x_.col(0) = ocp_.initial_state();
    for (const int q : ocp_.model().quaternion_offsets())
      for (int k = 0; k <= n_; ++k) x_.col(k).segment<4>(q).normalize();
    // Slacks that reproduce the guess: s_k = x_{k+1} (-) Phi(x_k, u_k).
    for (int k = 0; k < n_; ++k) {
      rk4_.step(x_.col(k), w_.col(k).head(nu_), ocp_.parameters(), ocp_.time_steps()[idx(k)], phi_);
      tangent_.minus(x_.col(k + 1), phi_, dx_);
      w_.col(k).tail(ns_) = dx_;
    }
  } else {
    x_.col(0) = ocp_.initial_state();
    for (int k = 0; k < n_; ++k) dynamics(k, x_.col(k), w_.col(k), x_.col(k + 1));
  }
  x_trial_ = x_;
  w_trial_ = w_;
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
  for (Stage& s : stages_) {
    for (Eigen::Index r = 0; r < s.lam_box.size(); ++r) s.lam_box[r] = multipliers[i++];
    for (Eigen::Index r = 0; r < s.lam_gen.size(); ++r) s.lam_gen[r] = multipliers[i++];
  }
  if (std::isfinite(penalty) && penalty > 0.0) set_penalty(std::min(penalty, options_.penalty_max));
}

int AltroSolver::multiplier_count() const {
  int m = 0;
  for (int k = 0; k <= n_; ++k) {
    int nb = 0;
    for (const Box& b : boxes(k)) nb += b.var < nx_ + nu_ ? 1 : 0;
    m += nb + general_rows(k);
  }
  return m;
}

std::vector<double> AltroSolver::multipliers() const {
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(multiplier_count()));
  for (int k = 0; k <= n_; ++k) {
    const Stage& s = stages_[idx(k)];
    const std::vector<Box>& list = boxes(k);
    for (std::size_t i = 0; i < list.size(); ++i)
      if (list[i].var < nx_ + nu_) out.push_back(s.lam_box[static_cast<Eigen::Index>(i)]);
    for (Eigen::Index r = 0; r < s.lam_gen.size(); ++r) out.push_back(s.lam_gen[r]);
  }
  return out;
}

Eigen::VectorXd AltroSolver::stage_multipliers(int k) const {
  const Stage& s = stages_[idx(k)];
  Eigen::VectorXd out(s.lam_box.size() + s.lam_gen.size());
  out << s.lam_box, s.lam_gen;
  return out;
}

core::Trajectory AltroSolver::trajectory() const {
  core::Trajectory t;
  t.t = transcription::knot_times(ocp_);
  t.x = x_;
  t.u = w_.topLeftCorner(nu_, n_);
  return t;
}

bool AltroSolver::drop_slacks() {
  // Closed-loop rollout of the inputs with the last gains' state feedback, slacks zero.
  x_trial_.col(0) = ocp_.initial_state();
  Eigen::MatrixXd u = w_.topRows(nu_);
  for (int k = 0; k < n_; ++k) {
    tangent_.minus(x_trial_.col(k), x_.col(k), dx_);
    u.col(k).noalias() += stages_[idx(k)].k.topRows(nu_) * dx_;
    rk4_.step(x_trial_.col(k), u.col(k), ocp_.parameters(), ocp_.time_steps()[idx(k)], phi_);
    x_trial_.col(k + 1) = phi_;
    if (!phi_.allFinite()) return false;
  }
  x_ = x_trial_;
  set_slack_mode(false);
  w_.topRows(nu_) = u;
  return true;
}

double AltroSolver::ilqr(double tolerance, bool relative, AltroResult& result, double& gradient, bool& failed) {
  // One iLQR solve with lambda and mu fixed.  Returns the final AL.
  failed = false;
  double rho = 0.0, drho = 1.0;
  const double phi = options_.regularization_scaling;
  double j = augmented_lagrangian();
  for (int it = 0; it < options_.max_iterations_inner; ++it) {
    if (result.ilqr_iterations >= options_.max_iterations_total || out_of_time()) return j;
    if (!expand()) {
      failed = true;
      result.status = core::StatusCode::nan_detected;
      result.message = "non-finite expansion (model or cost derivatives)";
      return j;
    }
    while (!backward_pass(rho)) {
      drho = std::max(drho * phi, phi);
      rho = std::max(rho * drho, options_.regularization_min);
      if (rho > options_.regularization_max) {
        failed = true;
        result.status = core::StatusCode::no_progress;
        result.message = "backward pass: Q_uu not positive definite at the largest regularization";
        return j;
      }
    }
    ++result.ilqr_iterations;
    gradient = gradient_measure();
    double alpha = 1.0, j_new = kInf;
    int trials = 0;
    bool accepted = false;
    const double expected_full = -expected_change(1.0);
    if (expected_full <= 0.0 || gradient < options_.gradient_tolerance) {
      // No descent predicted: converged for these multipliers.
      record(result, j, constraint_violation(), gradient, 0, 0.0);
      return j;
    }
    for (; trials < options_.max_line_search; ++trials, alpha *= 0.5) {
      j_new = rollout(alpha);
      const double expected = -expected_change(alpha);
      const double ratio = (j - j_new) / expected;
      if (std::isfinite(j_new) && ratio > options_.line_search_lower && ratio < options_.line_search_upper) {
        accepted = true;
        break;
      }
    }
    if (accepted) {
      accept_trial();
      const double dj = j - j_new;
      j = j_new;
      drho = std::min(drho / phi, 1.0 / phi);
      rho = rho * drho > options_.regularization_min ? rho * drho : 0.0;
      record(result, j, constraint_violation(), gradient, trials + 1, alpha);
      const double scale = relative ? std::max(1.0, std::abs(j)) : 1.0;
      if (dj < tolerance * scale) return j;
    } else {
      refresh_constraints(x_, w_);
      drho = std::max(drho * phi, phi);
      rho = std::max(rho * drho, options_.regularization_min);
      record(result, j, constraint_violation(), gradient, trials, 0.0);
      if (rho > options_.regularization_max) {
        failed = true;
        result.status = core::StatusCode::no_progress;
        result.message = "line search failed at the largest regularization";
        return j;
      }
    }
  }
  return j;
}

AltroSolver::AlEnd AltroSolver::run_al(double target, AltroResult& result, double& c, double& gradient) {
  bool failed = false;
  while (result.outer_iterations < options_.max_iterations_outer) {
    ++result.outer_iterations;
    const bool slack = ns_ > 0;
    const bool tight = !slack && c <= 10.0 * target;
    const bool per_row = options_.penalty_per_row;
    ilqr(tight ? options_.cost_tolerance : options_.cost_tolerance_intermediate, !tight, result, gradient, failed);
    if (slack) ++result.infeasible_iterations;
    if (failed) return AlEnd::failed;
    refresh_constraints(x_, w_);
    c = constraint_violation();
    if (slack) {
      double smax = 0.0;
      for (int k = 0; k < n_; ++k) smax = std::max(smax, w_.col(k).tail(ns_).cwiseAbs().maxCoeff());
      if (smax <= options_.slack_tolerance) {
        if (!drop_slacks()) {
          result.status = core::StatusCode::nan_detected;
          result.message = "the rollout that drops the slacks is not finite";
          return AlEnd::failed;
        }
        refresh_constraints(x_, w_);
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
    grow_penalties(per_row ? target : -1.0);
  }
  return AlEnd::iterations;
}

bool AltroSolver::try_projection(AltroResult& result, std::string& note) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!projection_) projection_ = std::make_unique<ActiveSetProjection>(*this);
  const Eigen::MatrixXd x_backup = x_, w_backup = w_;
  const ProjectionResult p = projection_->project(options_.constraint_tolerance, options_.max_projection_iterations);
  result.projection_iterations += p.iterations;
  result.time_projection_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (p.ok) return true;
  // A degenerate active set: back to the AL iterate.
  note += "; projection failed (" + p.message + ")";
  x_ = x_backup;
  w_ = w_backup;
  refresh_constraints(x_, w_);
  return false;
}

AltroResult AltroSolver::solve() {
  start_ = std::chrono::steady_clock::now();
  AltroResult result;
  if (!x_.allFinite() || !w_.allFinite()) {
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
  bool projected = false;
  if (end != AlEnd::failed && project && ns_ == 0 && c > tol && c <= kProjectionReach) {
    projected = try_projection(result, note);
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
  }
  result.time_ilqr_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count() - result.time_projection_s;
  refresh_constraints(x_, w_);
  result.c_max = std::max(constraint_violation(), max_defect());
  result.cost = ocp_.cost(x_, w_.topLeftCorner(nu_, n_));
  result.penalty = mu_;
  result.gradient = gradient;
  if (!std::isfinite(result.cost) || !std::isfinite(result.c_max)) {
    result.status = core::StatusCode::nan_detected;
    result.message = "non-finite cost or constraint values";
    return result;
  }
  if (end == AlEnd::failed) return result;
  const std::string where = " with c_max " + core::format_number(result.c_max) + note;
  if (ns_ > 0) {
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
  return result;
}

}  // namespace ocplab::backends::altro
