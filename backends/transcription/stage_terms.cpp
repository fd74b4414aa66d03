#include "backends/transcription/stage_terms.hpp"

#include "core/costs.hpp"

#include <limits>

namespace ocplab::backends::transcription {

StageTerms::StageTerms(const core::Ocp& ocp) : ocp_(ocp) {
  const int n = ocp.horizon();
  rows_.assign(static_cast<std::size_t>(n + 1), 0);
  soft_.resize(static_cast<std::size_t>(n + 1));
  for (int k = 0; k <= n; ++k) {
    for (const core::PathConstraint& c : ocp.path_constraints()) {
      if (!c.stages.contains(k, n)) continue;
      rows_[static_cast<std::size_t>(k)] += c.function->size();
      soft_[static_cast<std::size_t>(k)].insert(soft_[static_cast<std::size_t>(k)].end(),
                                                static_cast<std::size_t>(c.function->size()),
                                                c.soft ? &*c.soft : nullptr);
    }
  }
  quaternion_goal_.assign(static_cast<std::size_t>(ocp.nx()), false);
  if (!ocp.has_goal()) return;
  std::vector<core::ResidualSegment> segments;
  for (const core::StateGroup& g : ocp.model().state_groups()) {
    if (g.kind != core::GroupKind::quaternion) continue;
    bool all = true;
    for (int i = 0; i < g.size; ++i) all = all && ocp.goal_mask()[static_cast<std::size_t>(g.offset + i)];
    if (!all) continue;
    segments.push_back({g.name, 1.0, core::AttitudeResidual::dtheta});
    for (int i = 0; i < g.size; ++i) quaternion_goal_[static_cast<std::size_t>(g.offset + i)] = true;
  }
  if (segments.empty()) return;
  goal_residual_ = std::make_shared<core::TrackingResidual>(ocp.model(), segments);
  goal_data_.assign(static_cast<std::size_t>(ocp.nx() + ocp.nu()), 0.0);
  for (int i = 0; i < ocp.nx(); ++i) goal_data_[static_cast<std::size_t>(i)] = ocp.goal()[i];
}

const core::SoftPenalty* StageTerms::state_bound_soft(int k, int i) const {
  if (!ocp_.state_bounds_soft() || k < 1) return nullptr;
  if (k == ocp_.horizon() && ocp_.has_goal() && ocp_.goal_mask()[static_cast<std::size_t>(i)]) return nullptr;
  return &*ocp_.state_bounds_soft();
}

bool StageTerms::fixed_by_goal(int i) const {
  return ocp_.has_goal() && ocp_.goal_mask()[static_cast<std::size_t>(i)] && !quaternion_goal_[static_cast<std::size_t>(i)];
}

void StageTerms::goal_constraints(const Eigen::Ref<const Eigen::VectorXd>& x_n, Eigen::Ref<Eigen::VectorXd> g) const {
  if (goal_residual_) goal_residual_->evaluate(x_n, Eigen::VectorXd::Zero(ocp_.nu()), goal_data_, g);
}

void StageTerms::goal_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x_n, Eigen::Ref<Eigen::MatrixXd> jx) const {
  if (!goal_residual_) return;
  Eigen::VectorXd r(goal_rows());
  Eigen::MatrixXd ju(goal_rows(), ocp_.nu());
  goal_residual_->jacobian(x_n, Eigen::VectorXd::Zero(ocp_.nu()), goal_data_, r, jx, ju);
}

void StageTerms::add_goal_hessian(const Eigen::Ref<const Eigen::VectorXd>& x_n,
                                  const Eigen::Ref<const Eigen::VectorXd>& lambda, Eigen::Ref<Eigen::MatrixXd> h) const {
  if (!goal_residual_) return;
  const int nx = ocp_.nx(), nu = ocp_.nu(), m = goal_rows();
  Eigen::VectorXd r(m);
  Eigen::MatrixXd jx(m, nx), ju(m, nu), hg(nx + nu, nx + nu);
  goal_residual_->hessian(x_n, Eigen::VectorXd::Zero(nu), goal_data_, lambda, r, jx, ju, hg);
  h.topLeftCorner(nx, nx) += hg.topLeftCorner(nx, nx);
}

void StageTerms::fill_row_bounds(const std::vector<int>& row_of_stage, int defect_rows, std::span<double> g_l,
                                 std::span<double> g_u) const {
  const int n = ocp_.horizon();
  for (int k = 0; k <= n; ++k) {
    int row = row_of_stage[static_cast<std::size_t>(k)];
    if (k < n) {
      for (int i = 0; i < defect_rows; ++i, ++row) g_l[row] = g_u[row] = 0.0;
    }
    for (int i = 0; i < constraint_rows(k); ++i, ++row) {
      g_l[row] = -std::numeric_limits<double>::infinity();
      g_u[row] = 0.0;
    }
  }
  const auto ng = static_cast<int>(g_l.size());
  for (int row = ng - goal_rows(); row < ng; ++row) g_l[row] = g_u[row] = 0.0;
}

bool StageTerms::exact_hessian_available() const {
  return ocp_.nx() + ocp_.nu() <= core::VectorFunction::kMaxHessianInputs;
}

const std::vector<core::CostTerm>& StageTerms::costs_at(int k) const {
  return k < ocp_.horizon() ? ocp_.stage_costs() : ocp_.terminal_costs();
}

double StageTerms::cost(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                        const Eigen::Ref<const Eigen::VectorXd>& u) const {
  double total = 0.0;
  for (const core::CostTerm& t : costs_at(k)) {
    Eigen::VectorXd r(t.residual->size());
    t.residual->evaluate(x, u, ocp_.stage_data(k), r);
    total += r.dot(t.weights.cwiseProduct(r));
  }
  return total;
}

void StageTerms::add_cost_gradient(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                   const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> gx,
                                   Eigen::Ref<Eigen::VectorXd> gu) const {
  for (const core::CostTerm& t : costs_at(k)) {
    const int m = t.residual->size();
    Eigen::VectorXd r(m);
    Eigen::MatrixXd jx(m, ocp_.nx()), ju(m, ocp_.nu());
    t.residual->jacobian(x, u, ocp_.stage_data(k), r, jx, ju);
    const Eigen::VectorXd wr = 2.0 * t.weights.cwiseProduct(r);
    gx += jx.transpose() * wr;
    gu += ju.transpose() * wr;
  }
}

void StageTerms::add_cost_hessian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                  const Eigen::Ref<const Eigen::VectorXd>& u, double sigma,
                                  Eigen::Ref<Eigen::MatrixXd> h, bool gauss_newton) const {
  const int nx = ocp_.nx(), nu = ocp_.nu();
  for (const core::CostTerm& t : costs_at(k)) {
    const int m = t.residual->size();
    Eigen::VectorXd r(m);
    Eigen::MatrixXd jx(m, nx), ju(m, nu);
    Eigen::MatrixXd hr = Eigen::MatrixXd::Zero(nx + nu, nx + nu);
    if (gauss_newton) {
      t.residual->jacobian(x, u, ocp_.stage_data(k), r, jx, ju);
    } else {
      // First pass for r (the Hessian weights are 2 w_i r_i), then the weighted Hessian.
      t.residual->evaluate(x, u, ocp_.stage_data(k), r);
      const Eigen::VectorXd weights = 2.0 * t.weights.cwiseProduct(r);
      t.residual->hessian(x, u, ocp_.stage_data(k), weights, r, jx, ju, hr);
    }
    Eigen::MatrixXd j(m, nx + nu);
    j << jx, ju;
    h += sigma * (2.0 * j.transpose() * t.weights.asDiagonal() * j + hr);
  }
}

void StageTerms::constraints(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                             const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> g) const {
  int row = 0;
  for (const core::PathConstraint& c : ocp_.path_constraints()) {
    if (!c.stages.contains(k, ocp_.horizon())) continue;
    const int m = c.function->size();
    c.function->evaluate(x, u, ocp_.stage_data(k), g.segment(row, m));
    row += m;
  }
}

void StageTerms::constraint_jacobian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                     const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::MatrixXd> jx,
                                     Eigen::Ref<Eigen::MatrixXd> ju) const {
  int row = 0;
  for (const core::PathConstraint& c : ocp_.path_constraints()) {
    if (!c.stages.contains(k, ocp_.horizon())) continue;
    const int m = c.function->size();
    Eigen::VectorXd g(m);
    c.function->jacobian(x, u, ocp_.stage_data(k), g, jx.middleRows(row, m), ju.middleRows(row, m));
    row += m;
  }
}

std::size_t StageTerms::write_constraint_jacobian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                                  const Eigen::Ref<const Eigen::VectorXd>& u, std::span<double> values,
                                                  std::size_t v) const {
  const int m = constraint_rows(k);
  if (m == 0) return v;
  const int nx = ocp_.nx(), nu = ocp_.nu();
  const bool with_u = k < ocp_.horizon();
  Eigen::MatrixXd jx(m, nx), ju(m, nu);
  constraint_jacobian(k, x, with_u ? Eigen::VectorXd(u) : Eigen::VectorXd::Zero(nu), jx, ju);
  for (int r = 0; r < m; ++r) {
    for (int c = 0; c < nx; ++c) values[v++] = jx(r, c);
    if (with_u) {
      for (int c = 0; c < nu; ++c) values[v++] = ju(r, c);
    }
  }
  return v;
}

std::size_t StageTerms::write_goal_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x_n, std::span<double> values,
                                            std::size_t v) const {
  if (goal_rows() == 0) return v;
  Eigen::MatrixXd jg(goal_rows(), ocp_.nx());
  goal_jacobian(x_n, jg);
  for (int r = 0; r < jg.rows(); ++r) {
    for (int c = 0; c < jg.cols(); ++c) values[v++] = jg(r, c);
  }
  return v;
}

void StageTerms::add_constraint_hessian(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                        const Eigen::Ref<const Eigen::VectorXd>& u,
                                        const Eigen::Ref<const Eigen::VectorXd>& lambda,
                                        Eigen::Ref<Eigen::MatrixXd> h) const {
  const int nx = ocp_.nx(), nu = ocp_.nu();
  int row = 0;
  for (const core::PathConstraint& c : ocp_.path_constraints()) {
    if (!c.stages.contains(k, ocp_.horizon())) continue;
    const int m = c.function->size();
    if (!lambda.segment(row, m).isZero(0.0)) {
      Eigen::VectorXd g(m);
      Eigen::MatrixXd jx(m, nx), ju(m, nu), hc(nx + nu, nx + nu);
      c.function->hessian(x, u, ocp_.stage_data(k), lambda.segment(row, m), g, jx, ju, hc);
      h += hc;
    }
    row += m;
  }
}

}  // namespace ocplab::backends::transcription
