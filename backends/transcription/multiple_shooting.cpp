#include "backends/transcription/multiple_shooting.hpp"

#include <cmath>
#include <limits>
#include <tuple>

#include "core/validation.hpp"

namespace ocplab::backends::transcription {

MultipleShootingNlp::MultipleShootingNlp(const core::Ocp& ocp, const integrators::Rk4Options& rk4)
    : ocp_(ocp), terms_(ocp), rk4_(ocp.model(), rk4), n_(ocp.horizon()), nx_(ocp.nx()), nu_(ocp.nu()) {
  nz_ = n_ * (nx_ + nu_) + nx_;
  row_of_stage_.resize(static_cast<std::size_t>(n_ + 1));
  for (int k = 0; k <= n_; ++k) {
    row_of_stage_[static_cast<std::size_t>(k)] = ng_;
    ng_ += (k < n_ ? nx_ : terms_.goal_rows()) + terms_.constraint_rows(k);
  }
  // Jacobian structure, stage by stage (values are written in the same order).
  for (int k = 0; k <= n_; ++k) {
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    if (k < n_) {
      add_dense_block(jac_, row, x_offset(k), nx_, nx_ + nu_);
      for (int i = 0; i < nx_; ++i) jac_.add(row + i, x_offset(k + 1) + i);
      row += nx_;
    }
    add_dense_block(jac_, row, x_offset(k), terms_.constraint_rows(k), k < n_ ? nx_ + nu_ : nx_);
  }
  add_dense_block(jac_, ng_ - terms_.goal_rows(), x_offset(n_), terms_.goal_rows(), nx_);
  for (int k = 0; k <= n_; ++k) add_lower_triangle(hess_, x_offset(k), k < n_ ? nx_ + nu_ : nx_);
  // Default guess: the initial state held, zero inputs.
  set_guess(hold_initial_state(ocp));
}

void MultipleShootingNlp::bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
                                 std::span<double> g_u) const {
  for (int k = 0; k <= n_; ++k) {
    for (int i = 0; i < nx_; ++i) {
      double lo = ocp_.state_lower()[i], hi = ocp_.state_upper()[i];
      if (k == 0) std::tie(lo, hi) = ocp_.initial_state_range(i);
      if (k == n_ && terms_.fixed_by_goal(i)) lo = hi = ocp_.goal()[i];
      z_l[x_offset(k) + i] = lo;
      z_u[x_offset(k) + i] = hi;
    }
    if (k == n_) break;
    for (int i = 0; i < nu_; ++i) {
      z_l[u_offset(k) + i] = ocp_.input_lower()[i];
      z_u[u_offset(k) + i] = ocp_.input_upper()[i];
    }
  }
  terms_.fill_row_bounds(row_of_stage_, nx_, g_l, g_u);
}

std::vector<SoftSide> MultipleShootingNlp::soft_sides() const {
  std::vector<SoftSide> sides;
  for (int k = 0; k <= n_; ++k) {
    if (k >= 1)
      for (int i = 0; i < nx_; ++i) add_soft_state_bound(terms_, k, i, x_offset(k) + i, -1, sides);
    add_soft_path_rows(terms_, k, row_of_stage_[static_cast<std::size_t>(k)] + (k < n_ ? nx_ : 0), sides);
  }
  return sides;
}

void MultipleShootingNlp::initial_guess(std::span<double> z) const { std::copy(guess_.begin(), guess_.end(), z.begin()); }

void MultipleShootingNlp::set_guess(const core::Trajectory& guess) { guess_ = pack(guess); }

std::vector<double> MultipleShootingNlp::pack(const core::Trajectory& t) const {
  if (t.x.rows() != nx_ || t.x.cols() != n_ + 1 || t.u.rows() != nu_ || t.u.cols() < n_) {
    throw core::ValidationError("guess", "trajectory must be nx x (N+1) states and nu x N inputs");
  }
  std::vector<double> z(static_cast<std::size_t>(nz_));
  for (int k = 0; k <= n_; ++k) {
    Eigen::Map<Eigen::VectorXd>(z.data() + x_offset(k), nx_) = t.x.col(k);
    if (k < n_) Eigen::Map<Eigen::VectorXd>(z.data() + u_offset(k), nu_) = t.u.col(k);
  }
  return z;
}

core::Trajectory MultipleShootingNlp::trajectory(std::span<const double> z) const {
  core::Trajectory t;
  t.t = knot_times(ocp_);
  t.x.resize(nx_, n_ + 1);
  t.u.resize(nu_, n_);
  for (int k = 0; k <= n_; ++k) {
    t.x.col(k) = x_of(z, k);
    if (k < n_) t.u.col(k) = u_of(z, k);
  }
  return t;
}

bool MultipleShootingNlp::objective(std::span<const double> z, double& f) {
  if (!all_finite(z)) return false;
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  f = 0.0;
  for (int k = 0; k < n_; ++k) f += terms_.cost(k, x_of(z, k), u_of(z, k));
  f += terms_.cost(n_, x_of(z, n_), zero_u);
  return std::isfinite(f);
}

bool MultipleShootingNlp::gradient(std::span<const double> z, std::span<double> grad) {
  if (!all_finite(z)) return false;
  Eigen::Map<Eigen::VectorXd> g(grad.data(), nz_);
  g.setZero();
  Eigen::VectorXd gu_terminal = Eigen::VectorXd::Zero(nu_);
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  for (int k = 0; k < n_; ++k) {
    terms_.add_cost_gradient(k, x_of(z, k), u_of(z, k), g.segment(x_offset(k), nx_), g.segment(u_offset(k), nu_));
  }
  terms_.add_cost_gradient(n_, x_of(z, n_), zero_u, g.segment(x_offset(n_), nx_), gu_terminal);
  return g.allFinite();
}

bool MultipleShootingNlp::constraints(std::span<const double> z, std::span<double> g_out) {
  if (!all_finite(z)) return false;
  Eigen::Map<Eigen::VectorXd> g(g_out.data(), ng_);
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  Eigen::VectorXd xn(nx_);
  for (int k = 0; k <= n_; ++k) {
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    if (k < n_) {
      rk4_.step(x_of(z, k), u_of(z, k), ocp_.parameters(), ocp_.time_steps()[static_cast<std::size_t>(k)], xn);
      g.segment(row, nx_) = xn - x_of(z, k + 1);
      row += nx_;
    }
    const int m = terms_.constraint_rows(k);
    if (m > 0) terms_.constraints(k, x_of(z, k), k < n_ ? Eigen::VectorXd(u_of(z, k)) : zero_u, g.segment(row, m));
  }
  terms_.goal_constraints(x_of(z, n_), g.tail(terms_.goal_rows()));
  return g.allFinite();
}

bool MultipleShootingNlp::jacobian(std::span<const double> z, std::span<double> values) {
  if (!all_finite(z)) return false;
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  Eigen::VectorXd xn(nx_);
  Eigen::MatrixXd a(nx_, nx_), b(nx_, nu_);
  std::size_t v = 0;
  for (int k = 0; k <= n_; ++k) {
    if (k < n_) {
      rk4_.step_with_sensitivities(x_of(z, k), u_of(z, k), ocp_.parameters(),
                                   ocp_.time_steps()[static_cast<std::size_t>(k)], xn, a, b);
      for (int r = 0; r < nx_; ++r) {
        for (int c = 0; c < nx_; ++c) values[v++] = a(r, c);
        for (int c = 0; c < nu_; ++c) values[v++] = b(r, c);
      }
      for (int i = 0; i < nx_; ++i) values[v++] = -1.0;
    }
    v = terms_.write_constraint_jacobian(k, x_of(z, k), k < n_ ? Eigen::VectorXd(u_of(z, k)) : zero_u, values, v);
  }
  terms_.write_goal_jacobian(x_of(z, n_), values, v);
  return all_finite(values);
}

bool MultipleShootingNlp::hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
                                  std::span<double> values) {
  if (!has_hessian() || !all_finite(z) || !all_finite(lambda)) return false;
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  const Eigen::Map<const Eigen::VectorXd> lam(lambda.data(), ng_);
  Eigen::VectorXd xn(nx_);
  Eigen::MatrixXd a(nx_, nx_), b(nx_, nu_);
  std::size_t v = 0;
  for (int k = 0; k <= n_; ++k) {
    const int n = k < n_ ? nx_ + nu_ : nx_;
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nx_ + nu_, nx_ + nu_);
    const Eigen::VectorXd uk = k < n_ ? Eigen::VectorXd(u_of(z, k)) : zero_u;
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    const bool gn = hessian_mode_ == HessianMode::gauss_newton;
    if (k < n_ && !gn) {
      Eigen::MatrixXd hd(nx_ + nu_, nx_ + nu_);
      rk4_.step_second_order(x_of(z, k), uk, ocp_.parameters(), ocp_.time_steps()[static_cast<std::size_t>(k)],
                             lam.segment(row, nx_), xn, a, b, hd);
      h += hd;
    }
    if (k < n_) row += nx_;
    terms_.add_cost_hessian(k, x_of(z, k), uk, sigma, h, gn);
    const int m = terms_.constraint_rows(k);
    if (m > 0 && !gn) terms_.add_constraint_hessian(k, x_of(z, k), uk, lam.segment(row, m), h);
    if (k == n_ && !gn) terms_.add_goal_hessian(x_of(z, k), lam.tail(terms_.goal_rows()), h);
    for (int r = 0; r < n; ++r) {
      for (int c = 0; c <= r; ++c) values[v++] = h(r, c);
    }
  }
  return all_finite(values);
}

}  // namespace ocplab::backends::transcription
