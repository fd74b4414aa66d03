#include "backends/qp/condensed_qp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "core/validation.hpp"

namespace ocplab::qp {
namespace {

std::size_t idx(int k) { return static_cast<std::size_t>(k); }

}  // namespace

CondensedQp::CondensedQp(QpSolverOptions options) : inner_(options) { inner_.set_report_kkt(false); }

void CondensedQp::setup(const OcpQpDims& dims) {
  dims.validate();
  const int n = dims.horizon();
  for (int k = 1; k <= n; ++k) {
    if (dims.nx[idx(k)] != dims.nx[0])
      throw core::ValidationError("qp.dims.nx[" + std::to_string(k) + "]",
                                  "condensing needs the same nx at every stage (nx[0] = " +
                                      std::to_string(dims.nx[0]) + ", got " + std::to_string(dims.nx[idx(k)]) +
                                      ")");
  }
  for (int k = 1; k < n; ++k) {
    if (dims.nu[idx(k)] != dims.nu[0])
      throw core::ValidationError("qp.dims.nu[" + std::to_string(k) + "]",
                                  "condensing needs the same nu at stages 0..N-1 (nu[0] = " +
                                      std::to_string(dims.nu[0]) + ", got " + std::to_string(dims.nu[idx(k)]) +
                                      ")");
  }
  ready_ = false;
  dims_ = dims;
  n_ = n;
  nx_ = dims.nx[0];
  nu_ = dims.nu[0];
  nU_ = n_ * nu_;
  int capacity = n_ * nx_;
  int max_ng = 0;
  for (int ng : dims.ng) {
    capacity += ng;
    max_ng = std::max(max_ng, ng);
  }

  int total_soft = 0;
  for (int k = 0; k <= n; ++k) total_soft += dims.soft(k);
  OcpQpDims dense_dims;
  dense_dims.nx = {0, 0};
  dense_dims.nu = {nU_, 0};
  dense_dims.ng = {capacity, 0};
  if (total_soft > 0) dense_dims.ns = {total_soft, 0};
  soft_.assign(idx(total_soft), SoftSource{});
  dense_.resize(dense_dims);
  dense_sol_.resize(dense_dims);
  inner_.setup(dense_dims);

  gamma_ = Eigen::MatrixXd::Zero((n_ + 1) * nx_, nU_);
  xf_.assign(idx(n_ + 1), Eigen::VectorXd::Zero(nx_));
  lambda_ = lambda_next_ = Eigen::VectorXd::Zero(nx_);
  y_ = y_next_ = Eigen::MatrixXd::Zero(nx_, nu_);
  rows_.assign(idx(capacity), RowSource{});
  gtmp_ = Eigen::VectorXd::Zero(max_ng);
  rowtmp_ = Eigen::VectorXd::Zero(nU_);
  rows_used_ = 0;
  ready_ = true;
}

void CondensedQp::condense(const OcpQp& qp) {
  // Free response and the sensitivities H_kj: block row k + 1 of gamma is
  // A_k (block row k) with B_k appended in column block k.
  xf_[0] = qp.x0;
  for (int k = 0; k < n_; ++k) {
    const std::size_t s = idx(k);
    xf_[s + 1] = qp.b[s];
    xf_[s + 1].noalias() += qp.A[s] * xf_[s];
    if (k > 0) {
      gamma_.block((k + 1) * nx_, 0, nx_, k * nu_).noalias() =
          qp.A[s] * gamma_.block(k * nx_, 0, nx_, k * nu_);
    }
    gamma_.block((k + 1) * nx_, k * nu_, nx_, nu_) = qp.B[s];
  }

  // Hessian, lower block triangle, one column block j at a time:
  //   Y_N = Q_N H_Nj,  Y_k = Q_k H_kj + A_k^T Y_{k+1}          (k > j)
  //   block (i, j) = B_i^T Y_{i+1} + S_i H_ij  (i > j),   block (j, j) = R_j + B_j^T Y_{j+1}.
  Eigen::MatrixXd& hess = dense_.R[0];
  for (int j = 0; j < n_; ++j) {
    y_.noalias() = qp.Q[idx(n_)] * gamma_.block(n_ * nx_, j * nu_, nx_, nu_);
    for (int k = n_ - 1; k > j; --k) {
      const std::size_t s = idx(k);
      const auto hkj = gamma_.block(k * nx_, j * nu_, nx_, nu_);
      auto block = hess.block(k * nu_, j * nu_, nu_, nu_);
      block.noalias() = qp.B[s].transpose() * y_;
      block.noalias() += qp.S[s] * hkj;
      y_next_.noalias() = qp.Q[s] * hkj;
      y_next_.noalias() += qp.A[s].transpose() * y_;
      y_.swap(y_next_);
    }
    auto diag = hess.block(j * nu_, j * nu_, nu_, nu_);
    diag = qp.R[idx(j)];
    diag.noalias() += qp.B[idx(j)].transpose() * y_;
  }
  // Upper triangle: copies of the lower blocks; diagonal blocks symmetrized.
  for (int c = 0; c < nU_; ++c) {
    for (int r = c + 1; r < nU_; ++r) {
      if (r / nu_ == c / nu_) {
        const double v = 0.5 * (hess(r, c) + hess(c, r));
        hess(r, c) = hess(c, r) = v;
      } else {
        hess(c, r) = hess(r, c);
      }
    }
  }

  // Gradient: lambda_N = Q_N xf_N + q_N, g_k = r_k + S_k xf_k + B_k^T lambda_{k+1},
  // lambda_k = Q_k xf_k + q_k + A_k^T lambda_{k+1}.
  Eigen::VectorXd& grad = dense_.r[0];
  lambda_ = qp.q[idx(n_)];
  lambda_.noalias() += qp.Q[idx(n_)] * xf_[idx(n_)];
  for (int k = n_ - 1; k >= 0; --k) {
    const std::size_t s = idx(k);
    auto gk = grad.segment(k * nu_, nu_);
    gk = qp.r[s];
    gk.noalias() += qp.S[s] * xf_[s];
    gk.noalias() += qp.B[s].transpose() * lambda_;
    if (k > 0) {
      lambda_next_ = qp.q[s];
      lambda_next_.noalias() += qp.Q[s] * xf_[s];
      lambda_next_.noalias() += qp.A[s].transpose() * lambda_;
      lambda_.swap(lambda_next_);
    }
  }

  // Input bounds stay boxes.
  for (int k = 0; k < n_; ++k) {
    dense_.lbu[0].segment(k * nu_, nu_) = qp.lbu[idx(k)];
    dense_.ubu[0].segment(k * nu_, nu_) = qp.ubu[idx(k)];
  }
}

void CondensedQp::build_rows(const OcpQp& qp) {
  Eigen::MatrixXd& rows = dense_.D[0];
  Eigen::VectorXd& lg = dense_.lg[0];
  Eigen::VectorXd& ug = dense_.ug[0];
  const bool any_soft = !soft_.empty();
  int d = 0;  // dense soft rows so far (inputs first: they are the dense stage's rows 0..nU-1)
  // Each stage's soft rows in increasing order: x rows, then u rows, then general rows.
  const auto add_soft = [&](int k, int j, int dense_row) {
    const std::size_t s = idx(k);
    const auto e = static_cast<Eigen::Index>(j);
    dense_.idxs[0][idx(d)] = dense_row;
    dense_.zl[0][d] = qp.zl[s][e];
    dense_.zu[0][d] = qp.zu[s][e];
    dense_.Zl[0][d] = qp.Zl[s][e];
    dense_.Zu[0][d] = qp.Zu[s][e];
    soft_[idx(d)] = SoftSource{k, j};
    ++d;
  };
  const auto soft_index = [&](int k, int row) {  // index into idxs[k] of `row`, or -1
    if (!any_soft) return -1;
    const std::vector<int>& list = qp.idxs[idx(k)];
    const auto it = std::lower_bound(list.begin(), list.end(), row);
    return it != list.end() && *it == row ? static_cast<int>(it - list.begin()) : -1;
  };
  if (any_soft) {
    for (int k = 0; k < n_; ++k) {
      for (int i = 0; i < nu_; ++i) {
        if (const int j = soft_index(k, nx_ + i); j >= 0) add_soft(k, j, k * nu_ + i);
      }
    }
  }
  int r = 0;
  // State bounds of stages 1..N: row k nx + i of gamma, shifted by the free response.
  for (int k = 1; k <= n_; ++k) {
    const std::size_t s = idx(k);
    for (int i = 0; i < nx_; ++i) {
      const double lb = qp.lbx[s][i], ub = qp.ubx[s][i];
      const int j = soft_index(k, i);
      if (!std::isfinite(lb) && !std::isfinite(ub) && j < 0) continue;
      rows.row(r) = gamma_.row(k * nx_ + i);
      lg[r] = lb - xf_[s][i];
      ug[r] = ub - xf_[s][i];
      rows_[idx(r)] = RowSource{RowKind::state, k, i};
      if (j >= 0) add_soft(k, j, nU_ + r);
      ++r;
    }
  }
  // General rows: C_k (gamma block row k) + D_k in column block k.
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    const int nu_k = k < n_ ? nu_ : 0;
    for (int i = 0; i < qp.dims.ng[s]; ++i) {
      const double lb = qp.lg[s][i], ub = qp.ug[s][i];
      const int j = soft_index(k, nx_ + nu_k + i);
      if (!std::isfinite(lb) && !std::isfinite(ub) && j < 0) continue;
      rows.row(r).setZero();
      if (k > 0) {
        rowtmp_.head(k * nu_).noalias() = gamma_.block(k * nx_, 0, nx_, k * nu_).transpose() * qp.C[s].row(i).transpose();
        rows.row(r).head(k * nu_) = rowtmp_.head(k * nu_).transpose();
      }
      if (k < n_) rows.row(r).segment(k * nu_, nu_) = qp.D[s].row(i);
      const double offset = qp.C[s].row(i).dot(xf_[s]);
      lg[r] = lb - offset;
      ug[r] = ub - offset;
      rows_[idx(r)] = RowSource{RowKind::general, k, i};
      if (j >= 0) add_soft(k, j, nU_ + r);
      ++r;
    }
  }
  rows_used_ = r;
  // Padding: zero rows without bounds.
  const int pad = static_cast<int>(rows.rows()) - r;
  rows.bottomRows(pad).setZero();
  lg.tail(pad).setConstant(-kInf);
  ug.tail(pad).setConstant(kInf);
}

void CondensedQp::warm_start_dense(const OcpQpSolution& sol) {
  for (int k = 0; k < n_; ++k) {
    const std::size_t s = idx(k);
    dense_sol_.u[0].segment(k * nu_, nu_) = sol.u[s];
    dense_sol_.lam_lbu[0].segment(k * nu_, nu_) = sol.lam_lbu[s];
    dense_sol_.lam_ubu[0].segment(k * nu_, nu_) = sol.lam_ubu[s];
  }
  dense_sol_.lam_lg[0].setZero();
  dense_sol_.lam_ug[0].setZero();
  for (int r = 0; r < rows_used_; ++r) {
    const RowSource& src = rows_[idx(r)];
    const std::size_t s = idx(src.stage);
    const bool state = src.kind == RowKind::state;
    dense_sol_.lam_lg[0][r] = state ? sol.lam_lbx[s][src.index] : sol.lam_lg[s][src.index];
    dense_sol_.lam_ug[0][r] = state ? sol.lam_ubx[s][src.index] : sol.lam_ug[s][src.index];
  }
  for (std::size_t d = 0; d < soft_.size(); ++d) {
    const std::size_t s = idx(soft_[d].stage);
    const auto e = static_cast<Eigen::Index>(soft_[d].j), de = static_cast<Eigen::Index>(d);
    dense_sol_.sl[0][de] = sol.sl[s][e];
    dense_sol_.su[0][de] = sol.su[s][e];
    dense_sol_.lam_sl[0][de] = sol.lam_sl[s][e];
    dense_sol_.lam_su[0][de] = sol.lam_su[s][e];
  }
}

void CondensedQp::expand(const OcpQp& qp, OcpQpSolution& sol) {
  const Eigen::VectorXd& U = dense_sol_.u[0];
  // Primal: u from U, x by forward simulation.
  sol.x[0] = qp.x0;
  for (int k = 0; k < n_; ++k) {
    const std::size_t s = idx(k);
    sol.u[s] = U.segment(k * nu_, nu_);
    sol.x[s + 1] = qp.b[s];
    sol.x[s + 1].noalias() += qp.A[s] * sol.x[s];
    sol.x[s + 1].noalias() += qp.B[s] * sol.u[s];
  }

  // Bound and row multipliers; zero wherever the bound is infinite.
  for (int k = 0; k <= n_; ++k) {
    const std::size_t s = idx(k);
    sol.lam_lbx[s].setZero();
    sol.lam_ubx[s].setZero();
    sol.lam_lg[s].setZero();
    sol.lam_ug[s].setZero();
    if (k < n_) {
      sol.lam_lbu[s] = dense_sol_.lam_lbu[0].segment(k * nu_, nu_);
      sol.lam_ubu[s] = dense_sol_.lam_ubu[0].segment(k * nu_, nu_);
      for (int i = 0; i < nu_; ++i) {
        if (!std::isfinite(qp.lbu[s][i])) sol.lam_lbu[s][i] = 0.0;
        if (!std::isfinite(qp.ubu[s][i])) sol.lam_ubu[s][i] = 0.0;
      }
    }
  }
  for (int r = 0; r < rows_used_; ++r) {
    const RowSource& src = rows_[idx(r)];
    const std::size_t s = idx(src.stage);
    const int i = src.index;
    const double lam_lb = dense_sol_.lam_lg[0][r], lam_ub = dense_sol_.lam_ug[0][r];
    if (src.kind == RowKind::state) {
      sol.lam_lbx[s][i] = std::isfinite(qp.lbx[s][i]) ? lam_lb : 0.0;
      sol.lam_ubx[s][i] = std::isfinite(qp.ubx[s][i]) ? lam_ub : 0.0;
    } else {
      sol.lam_lg[s][i] = std::isfinite(qp.lg[s][i]) ? lam_lb : 0.0;
      sol.lam_ug[s][i] = std::isfinite(qp.ug[s][i]) ? lam_ub : 0.0;
    }
  }

  for (std::size_t d = 0; d < soft_.size(); ++d) {
    const std::size_t s = idx(soft_[d].stage);
    const auto e = static_cast<Eigen::Index>(soft_[d].j), de = static_cast<Eigen::Index>(d);
    sol.sl[s][e] = dense_sol_.sl[0][de];
    sol.su[s][e] = dense_sol_.su[0][de];
    sol.lam_sl[s][e] = dense_sol_.lam_sl[0][de];
    sol.lam_su[s][e] = dense_sol_.lam_su[0][de];
  }

  // Dynamics multipliers from the stationarity in x_k (k = N..1):
  //   pi_{k-1} = Q_k x_k + S_k^T u_k + q_k + A_k^T pi_k + lam_ubx - lam_lbx + C_k^T (lam_ug - lam_lg).
  for (int k = n_; k >= 1; --k) {
    const std::size_t s = idx(k);
    Eigen::VectorXd& pi = sol.pi[s - 1];
    pi = qp.q[s];
    pi.noalias() += qp.Q[s] * sol.x[s];
    if (k < n_) {
      pi.noalias() += qp.S[s].transpose() * sol.u[s];
      pi.noalias() += qp.A[s].transpose() * sol.pi[s];
    }
    pi += sol.lam_ubx[s];
    pi -= sol.lam_lbx[s];
    const int ng = qp.dims.ng[s];
    if (ng > 0) {
      auto diff = gtmp_.head(ng);
      diff = sol.lam_ug[s] - sol.lam_lg[s];
      pi.noalias() += qp.C[s].transpose() * diff;
    }
  }
}

QpStats CondensedQp::solve(const OcpQp& qp, OcpQpSolution& sol, bool warm_start) {
  QpStats stats;
  if (!ready_ || !(qp.dims == dims_)) {
    stats.status = core::StatusCode::invalid_input;
    stats.message = "QP dimensions differ from setup()";
    return stats;
  }
  if (!all_finite(qp)) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    stats.status = core::StatusCode::nan_detected;
    stats.message = "non-finite QP data";
    stats.objective = kNaN;
    stats.kkt = KktResiduals{kNaN, kNaN, kNaN, kNaN};
    return stats;
  }
  if (!qp.dims.ns.empty() && !qp.soft_rows_error().empty()) {
    stats.status = core::StatusCode::invalid_input;
    stats.message = "inconsistent soft rows (OcpQp::soft_rows_error names the entry)";
    return stats;
  }
  condense(qp);
  build_rows(qp);
  if (warm_start) warm_start_dense(sol);
  inner_.set_deadline(deadline_);
  const QpStats inner = inner_.solve(dense_, dense_sol_, warm_start);
  expand(qp, sol);
  stats.status = inner.status;
  stats.iterations = inner.iterations;
  stats.message = inner.message;
  stats.objective = objective(qp, sol);
  stats.kkt = kkt_residuals(qp, sol);
  return stats;
}

}  // namespace ocplab::qp
