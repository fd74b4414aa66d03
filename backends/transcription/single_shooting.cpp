#include "backends/transcription/single_shooting.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/validation.hpp"

namespace ocplab::backends::transcription {

SingleShootingNlp::SingleShootingNlp(const core::Ocp& ocp, const integrators::Rk4Options& rk4)
    : ocp_(ocp), terms_(ocp), rk4_(ocp.model(), rk4), n_(ocp.horizon()), nx_(ocp.nx()), nu_(ocp.nu()) {
  for (int i = 0; i < nx_; ++i) {
    const bool finite = std::isfinite(ocp.state_lower()[i]) || std::isfinite(ocp.state_upper()[i]);
    if (finite) bounded_.push_back(i);
    if (finite || terms_.fixed_by_goal(i)) bounded_last_.push_back(i);
  }
  row_of_stage_.resize(static_cast<std::size_t>(n_ + 1));
  for (int k = 0; k <= n_; ++k) {
    row_of_stage_[static_cast<std::size_t>(k)] = ng_;
    const int nb = k == 0 ? 0 : static_cast<int>(bounded(k).size());
    const int m = terms_.constraint_rows(k);
    // Bound rows depend on u_0 .. u_{k-1}; path rows also on u_k (k < N).
    add_dense_block(jac_, ng_, 0, nb, k * nu_);
    add_dense_block(jac_, ng_ + nb, 0, m, std::min(k + 1, n_) * nu_);
    ng_ += nb + m;
  }
  add_dense_block(jac_, ng_, 0, terms_.goal_rows(), n_ * nu_);
  ng_ += terms_.goal_rows();
  xs_.resize(nx_, n_ + 1);
  a_.assign(static_cast<std::size_t>(n_), Eigen::MatrixXd(nx_, nx_));
  b_.assign(static_cast<std::size_t>(n_), Eigen::MatrixXd(nx_, nu_));
  set_guess(hold_initial_state(ocp));
}

void SingleShootingNlp::bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
                               std::span<double> g_u) const {
  for (int k = 0; k < n_; ++k) {
    for (int i = 0; i < nu_; ++i) {
      z_l[static_cast<std::size_t>(k * nu_ + i)] = ocp_.input_lower()[i];
      z_u[static_cast<std::size_t>(k * nu_ + i)] = ocp_.input_upper()[i];
    }
  }
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k <= n_; ++k) {
    auto row = static_cast<std::size_t>(row_of_stage_[static_cast<std::size_t>(k)]);
    if (k > 0) {
      for (const int i : bounded(k)) {
        double lo = ocp_.state_lower()[i], hi = ocp_.state_upper()[i];
        if (k == n_ && terms_.fixed_by_goal(i)) lo = hi = ocp_.goal()[i];
        g_l[row] = lo;
        g_u[row++] = hi;
      }
    }
    for (int i = 0; i < terms_.constraint_rows(k); ++i, ++row) {
      g_l[row] = -inf;
      g_u[row] = 0.0;
    }
  }
  for (auto row = static_cast<std::size_t>(ng_ - terms_.goal_rows()); row < static_cast<std::size_t>(ng_); ++row)
    g_l[row] = g_u[row] = 0.0;
}

std::vector<SoftSide> SingleShootingNlp::soft_sides() const {
  std::vector<SoftSide> sides;
  for (int k = 0; k <= n_; ++k) {
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    if (k > 0) {
      for (const int i : bounded(k)) add_soft_state_bound(terms_, k, i, -1, row++, sides);
    }
    add_soft_path_rows(terms_, k, row, sides);
  }
  return sides;
}

void SingleShootingNlp::initial_guess(std::span<double> z) const { std::copy(guess_.begin(), guess_.end(), z.begin()); }

void SingleShootingNlp::set_guess(const core::Trajectory& guess) { guess_ = pack(guess); }

std::vector<double> SingleShootingNlp::pack(const core::Trajectory& t) const {
  if (t.u.rows() != nu_ || t.u.cols() < n_) throw core::ValidationError("guess", "inputs must be nu x N");
  std::vector<double> z(static_cast<std::size_t>(n_ * nu_));
  for (int k = 0; k < n_; ++k) Eigen::Map<Eigen::VectorXd>(z.data() + static_cast<std::ptrdiff_t>(k) * nu_, nu_) = t.u.col(k);
  return z;
}

core::Trajectory SingleShootingNlp::trajectory(std::span<const double> z) const {
  core::Trajectory t;
  t.t = knot_times(ocp_);
  t.u.resize(nu_, n_);
  for (int k = 0; k < n_; ++k) t.u.col(k) = u_of(z, k);
  if (simulate(z, false)) {
    t.x = xs_;
  } else {
    t.x = Eigen::MatrixXd::Constant(nx_, n_ + 1, std::numeric_limits<double>::quiet_NaN());
  }
  return t;
}

bool SingleShootingNlp::simulate(std::span<const double> z, bool sensitivities) const {
  if (!all_finite(z)) return false;
  const bool same = cached_ && z_cached_.size() == z.size() &&
                    std::memcmp(z_cached_.data(), z.data(), sizeof(double) * z.size()) == 0;
  if (same && (cached_sensitivities_ || !sensitivities)) return true;
  cached_ = false;
  xs_.col(0) = ocp_.initial_state();
  for (int k = 0; k < n_; ++k) {
    const double h = ocp_.time_steps()[static_cast<std::size_t>(k)];
    if (sensitivities) {
      rk4_.step_with_sensitivities(xs_.col(k), u_of(z, k), ocp_.parameters(), h, xs_.col(k + 1),
                                   a_[static_cast<std::size_t>(k)], b_[static_cast<std::size_t>(k)]);
    } else {
      rk4_.step(xs_.col(k), u_of(z, k), ocp_.parameters(), h, xs_.col(k + 1));
    }
    if (!xs_.col(k + 1).allFinite()) return false;
  }
  z_cached_.assign(z.begin(), z.end());
  cached_ = true;
  cached_sensitivities_ = sensitivities;
  return true;
}

Eigen::VectorXd SingleShootingNlp::stage_input(std::span<const double> z, int k) const {
  return k < n_ ? Eigen::VectorXd(u_of(z, k)) : Eigen::VectorXd::Zero(nu_);
}

bool SingleShootingNlp::objective(std::span<const double> z, double& f) {
  if (!simulate(z, false)) return false;
  f = 0.0;
  for (int k = 0; k <= n_; ++k) f += terms_.cost(k, xs_.col(k), stage_input(z, k));
  return std::isfinite(f);
}

bool SingleShootingNlp::gradient(std::span<const double> z, std::span<double> grad) {
  if (!simulate(z, true)) return false;
  Eigen::Map<Eigen::VectorXd> g(grad.data(), n_ * nu_);
  // Adjoint: lambda_N = dl_N/dx_N, lambda_k = dl_k/dx_k + A_k^T lambda_{k+1},
  // d f/du_k = dl_k/du_k + B_k^T lambda_{k+1}.
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(nx_), gx(nx_), gu(nu_);
  Eigen::VectorXd unused = Eigen::VectorXd::Zero(nu_);
  terms_.add_cost_gradient(n_, xs_.col(n_), stage_input(z, n_), lambda, unused);
  for (int k = n_ - 1; k >= 0; --k) {
    gx.setZero();
    gu.setZero();
    terms_.add_cost_gradient(k, xs_.col(k), u_of(z, k), gx, gu);
    g.segment(k * nu_, nu_) = gu + b_[static_cast<std::size_t>(k)].transpose() * lambda;
    lambda = gx + a_[static_cast<std::size_t>(k)].transpose() * lambda;
  }
  return g.allFinite();
}

bool SingleShootingNlp::constraints(std::span<const double> z, std::span<double> g_out) {
  if (!simulate(z, false)) return false;
  Eigen::Map<Eigen::VectorXd> g(g_out.data(), ng_);
  for (int k = 0; k <= n_; ++k) {
    int row = row_of_stage_[static_cast<std::size_t>(k)];
    if (k > 0) {
      for (const int i : bounded(k)) g[row++] = xs_(i, k);
    }
    const int m = terms_.constraint_rows(k);
    if (m > 0) terms_.constraints(k, xs_.col(k), stage_input(z, k), g.segment(row, m));
  }
  terms_.goal_constraints(xs_.col(n_), g.tail(terms_.goal_rows()));
  return g.allFinite();
}

bool SingleShootingNlp::jacobian(std::span<const double> z, std::span<double> values) {
  if (!simulate(z, true)) return false;
  // s = d x_k / d[u_0 .. u_{k-1}] (nx x k nu), advanced in place stage by stage.
  Eigen::MatrixXd s = Eigen::MatrixXd::Zero(nx_, n_ * nu_);
  std::size_t v = 0;
  for (int k = 0; k <= n_; ++k) {
    if (k > 0) {
      const auto& a = a_[static_cast<std::size_t>(k - 1)];
      if (k > 1) s.leftCols((k - 1) * nu_) = (a * s.leftCols((k - 1) * nu_)).eval();
      s.middleCols((k - 1) * nu_, nu_) = b_[static_cast<std::size_t>(k - 1)];
      for (const int i : bounded(k)) {
        for (int c = 0; c < k * nu_; ++c) values[v++] = s(i, c);
      }
    }
    const int m = terms_.constraint_rows(k);
    if (m > 0) {
      Eigen::MatrixXd jx(m, nx_), ju(m, nu_);
      terms_.constraint_jacobian(k, xs_.col(k), stage_input(z, k), jx, ju);
      const Eigen::MatrixXd jz = jx * s.leftCols(k * nu_);
      for (int r = 0; r < m; ++r) {
        for (int c = 0; c < k * nu_; ++c) values[v++] = jz(r, c);
        if (k < n_) {
          for (int c = 0; c < nu_; ++c) values[v++] = ju(r, c);
        }
      }
    }
  }
  if (terms_.goal_rows() > 0) {
    Eigen::MatrixXd jx(terms_.goal_rows(), nx_);
    terms_.goal_jacobian(xs_.col(n_), jx);
    const Eigen::MatrixXd jz = jx * s;
    for (int r = 0; r < jz.rows(); ++r) {
      for (int c = 0; c < jz.cols(); ++c) values[v++] = jz(r, c);
    }
  }
  return all_finite(values);
}

}  // namespace ocplab::backends::transcription
