#include "backends/altro/stage_functions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ocplab::backends::altro {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }
}  // namespace

StageFunctions::StageFunctions(const AltroProblem& problem, const integrators::Rk4Options& rk4)
    : problem_(problem), rk4_(problem.ocp().model(), rk4) {
  const int nx = problem.nx(), ndx = problem.ndx(), nu = problem.nu();
  auto make_buffers = [&](const std::vector<core::CostTerm>& costs, std::vector<CostBuffers>& out) {
    for (const core::CostTerm& c : costs) {
      CostBuffers t;
      const int m = c.residual->size();
      t.cost = &c;
      t.r = Eigen::VectorXd::Zero(m);
      t.jx = Eigen::MatrixXd::Zero(m, nx);
      t.ju = Eigen::MatrixXd::Zero(m, nu);
      t.jxt = t.wjxt = Eigen::MatrixXd::Zero(m, ndx);
      t.wr = Eigen::VectorXd::Zero(m);
      t.wju = Eigen::MatrixXd::Zero(m, nu);
      out.push_back(std::move(t));
    }
  };
  make_buffers(problem.ocp().stage_costs(), stage_costs_);
  make_buffers(problem.ocp().terminal_costs(), terminal_costs_);
  const int rows = std::max(problem.max_general_rows(), 1);
  jgx_ = Eigen::MatrixXd::Zero(rows, nx);
  jgu_ = Eigen::MatrixXd::Zero(rows, nu);
  zero_u_ = Eigen::VectorXd::Zero(nu);
  phi_ = Eigen::VectorXd::Zero(nx);
  x0_ = Eigen::VectorXd::Zero(nx);
  dx_ = Eigen::VectorXd::Zero(ndx);
  fx_ = Eigen::MatrixXd::Zero(nx, nx);
  fu_ = Eigen::MatrixXd::Zero(nx, nu);
  fx_tangent_ = Eigen::MatrixXd::Zero(nx, ndx);
}

Eigen::Ref<const Eigen::VectorXd> StageFunctions::stage_inputs(int k, const Eigen::Ref<const Eigen::VectorXd>& w) const {
  return k == problem_.horizon() ? Eigen::Ref<const Eigen::VectorXd>(zero_u_)
                                 : Eigen::Ref<const Eigen::VectorXd>(w.head(problem_.nu()));
}

double StageFunctions::cost(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                            const Eigen::Ref<const Eigen::VectorXd>& w) {
  const Eigen::Ref<const Eigen::VectorXd> u = stage_inputs(k, w);
  const std::span<const double> data = problem_.ocp().stage_data(k);
  double j = 0.0;
  for (CostBuffers& t : k == problem_.horizon() ? terminal_costs_ : stage_costs_) {
    t.cost->residual->evaluate(x, u, data, t.r);
    j += t.r.dot(t.cost->weights.cwiseProduct(t.r));
  }
  return j;
}

void StageFunctions::cost_expansion(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                    const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::MatrixXd> h,
                                    Eigen::Ref<Eigen::VectorXd> g) {
  // Gauss-Newton: h = 2 sum J^T W J, g = 2 sum J^T W r, state columns in the tangent space.
  const int ndx = problem_.ndx(), nu = problem_.nu();
  const bool last = k == problem_.horizon();
  const Eigen::Ref<const Eigen::VectorXd> u = stage_inputs(k, w);
  const std::span<const double> data = problem_.ocp().stage_data(k);
  h.setZero();
  g.setZero();
  for (CostBuffers& t : last ? terminal_costs_ : stage_costs_) {
    t.cost->residual->jacobian(x, u, data, t.r, t.jx, t.ju);
    problem_.tangent().right_basis(t.jx, x, t.jxt);
    const auto w2 = (2.0 * t.cost->weights).asDiagonal();
    t.wr.noalias() = w2 * t.r;
    t.wjxt.noalias() = w2 * t.jxt;
    g.head(ndx).noalias() += t.jxt.transpose() * t.wr;
    h.topLeftCorner(ndx, ndx).noalias() += t.jxt.transpose().lazyProduct(t.wjxt);
    if (!last) {
      t.wju.noalias() = w2 * t.ju;
      g.segment(ndx, nu).noalias() += t.ju.transpose() * t.wr;
      h.block(ndx, ndx, nu, nu).noalias() += t.ju.transpose().lazyProduct(t.wju);
      h.block(ndx, 0, nu, ndx).noalias() += t.ju.transpose().lazyProduct(t.wjxt);
    }
  }
  if (!last) h.topRightCorner(ndx, nu) = h.block(ndx, 0, nu, ndx).transpose();
}

void StageFunctions::box_values(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> c) const {
  const int nx = problem_.nx();
  const std::vector<BoxRow>& list = problem_.boxes(k);
  for (std::size_t i = 0; i < list.size(); ++i) {
    const BoxRow& b = list[i];
    const double v = b.var < nx ? x[b.var] : w[b.var - nx];
    c[static_cast<Eigen::Index>(i)] = b.sign * (v - b.bound);
  }
}

void StageFunctions::general_constraints(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                         const Eigen::Ref<const Eigen::VectorXd>& w, Eigen::Ref<Eigen::VectorXd> c,
                                         Eigen::MatrixXd* jac) {
  const int rows = problem_.general_rows(k);
  if (rows == 0) return;
  const int n = problem_.horizon(), ndx = problem_.ndx(), nu = problem_.nu();
  const bool last = k == n;
  const Eigen::Ref<const Eigen::VectorXd> u = stage_inputs(k, w);
  const std::span<const double> data = problem_.ocp().stage_data(k);
  int row = 0;
  for (const core::PathConstraint& pc : problem_.ocp().path_constraints()) {
    if (!pc.stages.contains(k, n)) continue;
    const int m = pc.function->size();
    if (jac) {
      pc.function->jacobian(x, u, data, c.segment(row, m), jgx_.middleRows(row, m), jgu_.middleRows(row, m));
    } else {
      pc.function->evaluate(x, u, data, c.segment(row, m));
    }
    row += m;
  }
  const transcription::StageTerms& terms = problem_.terms();
  const int goal = last ? terms.goal_rows() : 0;
  if (goal > 0) {
    terms.goal_constraints(x, c.segment(row, goal));
    if (jac) {
      terms.goal_jacobian(x, jgx_.middleRows(row, goal));
      jgu_.middleRows(row, goal).setZero();
    }
  }
  if (jac) {
    jac->setZero();
    problem_.tangent().right_basis(jgx_.topRows(rows), x, jac->leftCols(ndx));
    if (!last) jac->middleCols(ndx, nu) = jgu_.topRows(rows);
  }
}

void StageFunctions::row_values(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                const Eigen::Ref<const Eigen::VectorXd>& w, RowValues& c) {
  box_values(k, x, w, c.box);
  general_constraints(k, x, w, c.gen, nullptr);
}

double StageFunctions::max_violation(int k, const RowValues& c) const {
  double v = 0.0;
  const std::vector<BoxRow>& list = problem_.boxes(k);
  for (std::size_t i = 0; i < list.size(); ++i)
    v = std::max(v, violation(c.box[static_cast<Eigen::Index>(i)], list[i].equality));
  for (int i = 0; i < problem_.general_rows(k); ++i) v = std::max(v, violation(c.gen[i], problem_.general_equality(k, i)));
  return v;
}

const Eigen::VectorXd& StageFunctions::step(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                            const Eigen::Ref<const Eigen::VectorXd>& u) {
  const core::Ocp& ocp = problem_.ocp();
  rk4_.step(x, u, ocp.parameters(), ocp.time_steps()[idx(k)], phi_);
  return phi_;
}

const Eigen::VectorXd& StageFunctions::step_with_jacobians(int k, const Eigen::Ref<const Eigen::VectorXd>& x,
                                                           const Eigen::Ref<const Eigen::VectorXd>& u) {
  const core::Ocp& ocp = problem_.ocp();
  rk4_.step_with_sensitivities(x, u, ocp.parameters(), ocp.time_steps()[idx(k)], phi_, fx_, fu_);
  problem_.tangent().right_basis(fx_, x, fx_tangent_);
  return phi_;
}

void StageFunctions::tangent_jacobians(const Eigen::Ref<const Eigen::VectorXd>& at, Eigen::Ref<Eigen::MatrixXd> a,
                                       Eigen::Ref<Eigen::MatrixXd> b) const {
  problem_.tangent().left_pseudo_inverse(fx_tangent_, at, a);
  problem_.tangent().left_pseudo_inverse(fu_, at, b);
}

double StageFunctions::max_defect(const Eigen::MatrixXd& x, const Eigen::MatrixXd& w) {
  const core::TangentSpace& tangent = problem_.tangent();
  problem_.initial_state(x.col(0), x0_);  // x_0's free components: their distance to their ranges
  tangent.minus(x.col(0), x0_, dx_);
  double d = dx_.cwiseAbs().maxCoeff();
  for (int k = 0; k < problem_.horizon(); ++k) {
    tangent.minus(step(k, x.col(k), w.col(k).head(problem_.nu())), x.col(k + 1), dx_);
    d = std::max(d, dx_.cwiseAbs().maxCoeff());
  }
  return std::isfinite(d) ? d : std::numeric_limits<double>::infinity();
}

}  // namespace ocplab::backends::altro
