#include "backends/transcription/collocation.hpp"

#include <cmath>
#include <limits>
#include <tuple>

#include "core/validation.hpp"

namespace ocplab::backends::transcription {
namespace {
// Simpson weights of an interval's stage cost at its knot, midpoint and next knot.
constexpr double kSimpson[3] = {1.0 / 6.0, 4.0 / 6.0, 1.0 / 6.0};
}  // namespace

HermiteSimpsonNlp::HermiteSimpsonNlp(const core::Ocp& ocp)
    : ocp_(ocp), terms_(ocp), n_(ocp.horizon()), nx_(ocp.nx()), nu_(ocp.nu()) {
  np_ = 2 * n_ + 1;
  nz_ = np_ * (nx_ + nu_);
  row_of_stage_.resize(static_cast<std::size_t>(n_ + 1));
  for (int k = 0; k <= n_; ++k) {
    row_of_stage_[static_cast<std::size_t>(k)] = ng_;
    ng_ += (k < n_ ? 2 * nx_ : terms_.goal_rows()) + terms_.constraint_rows(k);
  }
  for (int k = 0; k <= n_; ++k) {
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    if (k < n_) {
      add_dense_block(jac_, row, point_offset(2 * k), 2 * nx_, 3 * (nx_ + nu_));
      row += 2 * nx_;
    }
    add_dense_block(jac_, row, point_offset(2 * k), terms_.constraint_rows(k), k < n_ ? nx_ + nu_ : nx_);
  }
  add_dense_block(jac_, ng_ - terms_.goal_rows(), point_offset(2 * n_), terms_.goal_rows(), nx_);
  for (int j = 0; j < np_; ++j) add_lower_triangle(hess_, point_offset(j), nx_ + nu_);
  f_.assign(static_cast<std::size_t>(np_), Eigen::VectorXd(nx_));
  fx_.assign(static_cast<std::size_t>(np_), Eigen::MatrixXd(nx_, nx_));
  fu_.assign(static_cast<std::size_t>(np_), Eigen::MatrixXd(nx_, nu_));
  set_guess(hold_initial_state(ocp));
}

void HermiteSimpsonNlp::bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
                               std::span<double> g_u) const {
  for (int j = 0; j < np_; ++j) {
    const int o = point_offset(j);
    for (int i = 0; i < nx_; ++i) {
      double lo = ocp_.state_lower()[i], hi = ocp_.state_upper()[i];
      if (j == 0) std::tie(lo, hi) = ocp_.initial_state_range(i);
      if (j == np_ - 1 && terms_.fixed_by_goal(i)) lo = hi = ocp_.goal()[i];
      z_l[o + i] = lo;
      z_u[o + i] = hi;
    }
    for (int i = 0; i < nu_; ++i) {
      z_l[o + nx_ + i] = ocp_.input_lower()[i];
      z_u[o + nx_ + i] = ocp_.input_upper()[i];
    }
  }
  terms_.fill_row_bounds(row_of_stage_, 2 * nx_, g_l, g_u);
}

std::vector<SoftSide> HermiteSimpsonNlp::soft_sides() const {
  // The midpoints carry the state bounds as the knots do, and so their soft sides:
  // point j is priced with stage ceil(j / 2)'s bounds (only x_N's goal components
  // differ, and they are hard).
  std::vector<SoftSide> sides;
  for (int j = 1; j < np_; ++j) {
    for (int i = 0; i < nx_; ++i) add_soft_state_bound(terms_, (j + 1) / 2, i, point_offset(j) + i, -1, sides);
  }
  for (int k = 0; k <= n_; ++k) {
    add_soft_path_rows(terms_, k, row_of_stage_[static_cast<std::size_t>(k)] + (k < n_ ? 2 * nx_ : 0), sides);
  }
  return sides;
}

void HermiteSimpsonNlp::initial_guess(std::span<double> z) const { std::copy(guess_.begin(), guess_.end(), z.begin()); }

void HermiteSimpsonNlp::set_guess(const core::Trajectory& guess) { guess_ = pack(guess); }

std::vector<double> HermiteSimpsonNlp::pack(const core::Trajectory& t) const {
  if (t.x.rows() != nx_ || t.x.cols() != n_ + 1 || t.u.rows() != nu_ || t.u.cols() < n_) {
    throw core::ValidationError("guess", "trajectory must be nx x (N+1) states and nu x N inputs");
  }
  const core::Model& m = ocp_.model();
  std::vector<double> z(static_cast<std::size_t>(nz_));
  auto put = [&](int point, const Eigen::VectorXd& x, const Eigen::VectorXd& u) {
    Eigen::Map<Eigen::VectorXd>(z.data() + point_offset(point), nx_) = x;
    Eigen::Map<Eigen::VectorXd>(z.data() + point_offset(point) + nx_, nu_) = u;
  };
  // Knot k carries u_k (the last knot repeats u_{N-1}), the midpoint u_k; the
  // midpoint state follows the Hermite row with exactly those knot inputs.
  auto knot_input = [&](int k) -> Eigen::VectorXd { return t.u.col(std::min(k, n_ - 1)); };
  Eigen::VectorXd fk(nx_), fk1(nx_);
  for (int k = 0; k <= n_; ++k) {
    put(2 * k, t.x.col(k), knot_input(k));
    if (k == n_) break;
    m.evaluate(t.x.col(k), knot_input(k), ocp_.parameters(), fk);
    m.evaluate(t.x.col(k + 1), knot_input(k + 1), ocp_.parameters(), fk1);
    const Eigen::VectorXd xm = 0.5 * (t.x.col(k) + t.x.col(k + 1)) + dt(k) / 8.0 * (fk - fk1);
    put(2 * k + 1, xm, knot_input(k));
  }
  return z;
}

core::Trajectory HermiteSimpsonNlp::trajectory(std::span<const double> z) const {
  core::Trajectory t;
  t.t = knot_times(ocp_);
  t.x.resize(nx_, n_ + 1);
  t.u.resize(nu_, n_);
  for (int k = 0; k <= n_; ++k) {
    t.x.col(k) = x_at(z, 2 * k);
    // The interval's mean input (Simpson's rule over u_k, um_k, u_k+1): the input
    // that, held over the interval, gives the same impulse.
    if (k < n_) {
      t.u.col(k) = kSimpson[0] * u_at(z, 2 * k) + kSimpson[1] * u_at(z, 2 * k + 1) + kSimpson[2] * u_at(z, 2 * k + 2);
    }
  }
  return t;
}

void HermiteSimpsonNlp::evaluate_dynamics(std::span<const double> z, bool with_jacobians) {
  const core::Model& m = ocp_.model();
  for (int j = 0; j < np_; ++j) {
    const auto sj = static_cast<std::size_t>(j);
    if (with_jacobians) {
      m.jacobian(x_at(z, j), u_at(z, j), ocp_.parameters(), f_[sj], fx_[sj], fu_[sj]);
    } else {
      m.evaluate(x_at(z, j), u_at(z, j), ocp_.parameters(), f_[sj]);
    }
  }
}

bool HermiteSimpsonNlp::objective(std::span<const double> z, double& f) {
  if (!all_finite(z)) return false;
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  f = 0.0;
  for (int k = 0; k < n_; ++k) {
    for (int q = 0; q < 3; ++q) f += kSimpson[q] * terms_.cost(k, x_at(z, 2 * k + q), u_at(z, 2 * k + q));
  }
  f += terms_.cost(n_, x_at(z, 2 * n_), zero_u);
  return std::isfinite(f);
}

bool HermiteSimpsonNlp::gradient(std::span<const double> z, std::span<double> grad) {
  if (!all_finite(z)) return false;
  Eigen::Map<Eigen::VectorXd> g(grad.data(), nz_);
  g.setZero();
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  Eigen::VectorXd gx(nx_), gu(nu_);
  for (int k = 0; k < n_; ++k) {
    for (int q = 0; q < 3; ++q) {
      const int j = 2 * k + q;
      gx.setZero();
      gu.setZero();
      terms_.add_cost_gradient(k, x_at(z, j), u_at(z, j), gx, gu);
      g.segment(point_offset(j), nx_) += kSimpson[q] * gx;
      g.segment(point_offset(j) + nx_, nu_) += kSimpson[q] * gu;
    }
  }
  gu.setZero();
  terms_.add_cost_gradient(n_, x_at(z, 2 * n_), zero_u, g.segment(point_offset(2 * n_), nx_), gu);
  return g.allFinite();
}

bool HermiteSimpsonNlp::constraints(std::span<const double> z, std::span<double> g_out) {
  if (!all_finite(z)) return false;
  evaluate_dynamics(z, false);
  Eigen::Map<Eigen::VectorXd> g(g_out.data(), ng_);
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  for (int k = 0; k <= n_; ++k) {
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    if (k < n_) {
      const double h = dt(k);
      const auto& fk = f_[static_cast<std::size_t>(2 * k)];
      const auto& fm = f_[static_cast<std::size_t>(2 * k + 1)];
      const auto& fk1 = f_[static_cast<std::size_t>(2 * k + 2)];
      g.segment(row, nx_) = x_at(z, 2 * k + 1) - 0.5 * (x_at(z, 2 * k) + x_at(z, 2 * k + 2)) - h / 8.0 * (fk - fk1);
      g.segment(row + nx_, nx_) = x_at(z, 2 * k + 2) - x_at(z, 2 * k) - h / 6.0 * (fk + 4.0 * fm + fk1);
      row += 2 * nx_;
    }
    const int m = terms_.constraint_rows(k);
    if (m > 0) {
      terms_.constraints(k, x_at(z, 2 * k), k < n_ ? Eigen::VectorXd(u_at(z, 2 * k)) : zero_u, g.segment(row, m));
    }
  }
  terms_.goal_constraints(x_at(z, 2 * n_), g.tail(terms_.goal_rows()));
  return g.allFinite();
}

bool HermiteSimpsonNlp::jacobian(std::span<const double> z, std::span<double> values) {
  if (!all_finite(z)) return false;
  evaluate_dynamics(z, true);
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  const int w = 3 * (nx_ + nu_);
  std::size_t v = 0;
  for (int k = 0; k <= n_; ++k) {
    if (k < n_) {
      const double h = dt(k);
      // Dense 2 nx x 3 (nx + nu) block over the points 2k, 2k+1, 2k+2.
      Eigen::MatrixXd block = Eigen::MatrixXd::Zero(2 * nx_, w);
      const int s = nx_ + nu_;
      const Eigen::MatrixXd eye = Eigen::MatrixXd::Identity(nx_, nx_);
      const auto p0 = static_cast<std::size_t>(2 * k), pm = p0 + 1, p1 = p0 + 2;
      // Hermite midpoint rows.
      block.block(0, 0, nx_, nx_) = -0.5 * eye - h / 8.0 * fx_[p0];
      block.block(0, nx_, nx_, nu_) = -h / 8.0 * fu_[p0];
      block.block(0, s, nx_, nx_) = eye;
      block.block(0, 2 * s, nx_, nx_) = -0.5 * eye + h / 8.0 * fx_[p1];
      block.block(0, 2 * s + nx_, nx_, nu_) = h / 8.0 * fu_[p1];
      // Simpson defect rows.
      block.block(nx_, 0, nx_, nx_) = -eye - h / 6.0 * fx_[p0];
      block.block(nx_, nx_, nx_, nu_) = -h / 6.0 * fu_[p0];
      block.block(nx_, s, nx_, nx_) = -4.0 * h / 6.0 * fx_[pm];
      block.block(nx_, s + nx_, nx_, nu_) = -4.0 * h / 6.0 * fu_[pm];
      block.block(nx_, 2 * s, nx_, nx_) = eye - h / 6.0 * fx_[p1];
      block.block(nx_, 2 * s + nx_, nx_, nu_) = -h / 6.0 * fu_[p1];
      for (int r = 0; r < 2 * nx_; ++r) {
        for (int c = 0; c < w; ++c) values[v++] = block(r, c);
      }
    }
    v = terms_.write_constraint_jacobian(k, x_at(z, 2 * k), k < n_ ? Eigen::VectorXd(u_at(z, 2 * k)) : zero_u, values, v);
  }
  terms_.write_goal_jacobian(x_at(z, 2 * n_), values, v);
  return all_finite(values);
}

bool HermiteSimpsonNlp::hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
                                std::span<double> values) {
  if (!has_hessian() || !all_finite(z) || !all_finite(lambda)) return false;
  const core::Model& m = ocp_.model();
  const Eigen::Map<const Eigen::VectorXd> lam(lambda.data(), ng_);
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu_);
  const int s = nx_ + nu_;
  Eigen::VectorXd f(nx_);
  Eigen::MatrixXd fx(nx_, nx_), fu(nx_, nu_), hf(s, s);
  std::size_t v = 0;
  for (int j = 0; j < np_; ++j) {
    // Weight of f at this point in the Lagrangian of the collocation rows.
    Eigen::VectorXd mu = Eigen::VectorXd::Zero(nx_);
    const bool knot = j % 2 == 0;
    const int k = j / 2;
    if (knot) {
      if (k < n_) {
        const int row = row_of_stage_[static_cast<std::size_t>(k)];
        mu += -dt(k) / 8.0 * lam.segment(row, nx_) - dt(k) / 6.0 * lam.segment(row + nx_, nx_);
      }
      if (k > 0) {
        const int row = row_of_stage_[static_cast<std::size_t>(k - 1)];
        mu += dt(k - 1) / 8.0 * lam.segment(row, nx_) - dt(k - 1) / 6.0 * lam.segment(row + nx_, nx_);
      }
    } else {
      const int row = row_of_stage_[static_cast<std::size_t>(k)];
      mu += -4.0 * dt(k) / 6.0 * lam.segment(row + nx_, nx_);
    }
    const bool gn = hessian_mode_ == HessianMode::gauss_newton;
    Eigen::MatrixXd h = Eigen::MatrixXd::Zero(s, s);
    if (!gn) {
      m.hessian(x_at(z, j), u_at(z, j), ocp_.parameters(), mu, f, fx, fu, hf);
      h = hf;
    }
    // Simpson-weighted stage costs of the intervals this point belongs to.
    if (knot) {
      if (k < n_) terms_.add_cost_hessian(k, x_at(z, j), u_at(z, j), sigma * kSimpson[0], h, gn);
      if (k > 0) terms_.add_cost_hessian(k - 1, x_at(z, j), u_at(z, j), sigma * kSimpson[2], h, gn);
    } else {
      terms_.add_cost_hessian(k, x_at(z, j), u_at(z, j), sigma * kSimpson[1], h, gn);
    }
    if (knot) {
      const Eigen::VectorXd uk = k < n_ ? Eigen::VectorXd(u_at(z, j)) : zero_u;
      Eigen::MatrixXd hk = Eigen::MatrixXd::Zero(s, s);
      if (k == n_) terms_.add_cost_hessian(k, x_at(z, j), uk, sigma, hk, gn);
      const int rows = terms_.constraint_rows(k);
      if (rows > 0 && !gn) {
        const int row = row_of_stage_[static_cast<std::size_t>(k)] + (k < n_ ? 2 * nx_ : 0);
        terms_.add_constraint_hessian(k, x_at(z, j), uk, lam.segment(row, rows), hk);
      }
      // At the terminal knot the stage terms see u = 0: their input block is dropped.
      if (k == n_) {
        hk.bottomRows(nu_).setZero();
        hk.rightCols(nu_).setZero();
        if (!gn) terms_.add_goal_hessian(x_at(z, j), lam.tail(terms_.goal_rows()), hk);
      }
      h += hk;
    }
    for (int r = 0; r < s; ++r) {
      for (int c = 0; c <= r; ++c) values[v++] = h(r, c);
    }
  }
  return all_finite(values);
}

}  // namespace ocplab::backends::transcription
