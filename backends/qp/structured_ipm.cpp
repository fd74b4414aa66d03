#include "backends/qp/structured_ipm.hpp"

#include "core/dense_kernels.hpp"

#include <algorithm>
#include <cmath>

#include "core/dense_kernels.hpp"
#include "core/validation.hpp"

namespace ocplab::qp {
namespace {

std::size_t idx(int k) { return static_cast<std::size_t>(k); }

constexpr double kInitialSlack = 1e-2;  // floor of the initial slacks (1 and 1e-1, 1e-3 need more iterations on the free-flyer QPs)
// Cold start: lam = mu0 / s.  Against lam = 1 (until 2026-12-18) on bench_rti's QPs:
// single 10/10/12 -> 7/8/10 iterations at N = 20/60/200, formation 13/19/18 -> 6/15/14
// (mu0 = 1: 7/15/17; 0.01: 20/23/24).
constexpr double kInitialComplementarity = 0.5;
// Warm start (from a solution): slacks and multipliers floored here only.  The
// preparation's solution at the predicted state is close to the feedback's QP:
// in bench_rti's ipm_in_loop 3.0-4.0 iterations per tick (1e-2: 4.3-5.1, 1e-6: 2-3).
constexpr double kWarmFloor = 1e-4;
constexpr double kDivergedMultiplier = 1e12;  // multipliers beyond this: dual unbounded, primal infeasible
constexpr double kFractionToBoundary = 0.995;
constexpr double kStationarityFloor = 1e-12;     // relative to kkt_scale: the reachable stationarity
constexpr double kComplementarityFloor = 1e-14;  // and complementarity (cost weights x 1e6 hit max_iterations without)

}  // namespace

StructuredIpm::StructuredIpm(QpSolverOptions options) { set_options(options); }

void StructuredIpm::set_options(const QpSolverOptions& options) {
  std::string error;
  if (!options.is_valid(&error)) throw core::ValidationError("qp", error);
  options_ = options;
}

void StructuredIpm::setup(const OcpQpDims& dims) {
  dims.validate();
  dims_ = dims;
  riccati_.setup(dims);
  const int n = dims.horizon();
  stages_.assign(idx(n + 1), Stage{});
  zero_x0_ = Eigen::VectorXd::Zero(dims.nx[0]);
  for (auto* v : {&rdx_, &rdu_, &dx_, &du_}) v->resize(idx(n + 1));
  for (auto* v : {&rp_, &dpi_}) v->resize(idx(n));
  for (int k = 0; k <= n; ++k) {
    const int nx = dims.nx[idx(k)], nu = dims.nu[idx(k)], ng = dims.ng[idx(k)];
    Stage& st = stages_[idx(k)];
    const std::size_t cap = idx(2 * (nx + nu + ng));
    st.kind.resize(cap);
    st.index.resize(cap);
    st.sigma.resize(cap);
    st.bound.resize(cap);
    st.soft.assign(cap, -1);
    for (auto* v : {&st.s, &st.lam, &st.ds, &st.dlam, &st.rs, &st.rc, &st.w, &st.z, &st.zz, &st.xi, &st.eta, &st.dxi,
                    &st.deta, &st.rxi, &st.rcxi, &st.dd, &st.gg})
      *v = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(cap));
    st.gv = st.gw = st.gr = Eigen::VectorXd::Zero(ng);
    st.wc = Eigen::MatrixXd::Zero(ng, nx);
    st.wd = Eigen::MatrixXd::Zero(ng, nu);
    rdx_[idx(k)] = dx_[idx(k)] = Eigen::VectorXd::Zero(nx);
    rdu_[idx(k)] = du_[idx(k)] = Eigen::VectorXd::Zero(nu);
    if (k < n) rp_[idx(k)] = dpi_[idx(k)] = Eigen::VectorXd::Zero(dims.nx[idx(k + 1)]);
  }
}

void StructuredIpm::collect_constraints(const OcpQp& qp) {
  total_m_ = 0;
  total_soft_ = 0;
  for (int k = 0; k <= qp.horizon(); ++k) {
    Stage& st = stages_[idx(k)];
    const std::size_t s = idx(k);
    const int nx = qp.dims.nx[s], nu = qp.dims.nu[s];
    const int ns = qp.dims.soft(k);
    int m = 0;
    int next_soft = 0;  // soft rows are strictly increasing: walk them with the rows
    auto add = [&](Kind kind, int i, double sigma, double bound, int soft) {
      st.kind[idx(m)] = kind;
      st.index[idx(m)] = i;
      st.sigma[idx(m)] = sigma;
      st.bound[idx(m)] = bound;
      st.soft[idx(m)] = soft;
      if (soft >= 0) {
        const auto j = static_cast<Eigen::Index>(soft);
        st.z[m] = sigma > 0 ? qp.zl[s][j] : qp.zu[s][j];
        st.zz[m] = sigma > 0 ? qp.Zl[s][j] : qp.Zu[s][j];
        ++total_soft_;
      }
      ++m;
    };
    auto add_box = [&](Kind kind, const Eigen::VectorXd& lb, const Eigen::VectorXd& ub, int offset) {
      for (int i = 0; i < lb.size(); ++i) {
        int soft = -1;
        if (next_soft < ns && qp.idxs[s][idx(next_soft)] == offset + i) soft = next_soft++;
        if (std::isfinite(lb[i])) add(kind, i, 1.0, lb[i], soft);
        if (std::isfinite(ub[i])) add(kind, i, -1.0, ub[i], soft);
      }
    };
    if (k > 0) add_box(Kind::x, qp.lbx[s], qp.ubx[s], 0);
    add_box(Kind::u, qp.lbu[s], qp.ubu[s], nx);
    add_box(Kind::g, qp.lg[s], qp.ug[s], nx + nu);
    st.m = m;
    total_m_ += m;
  }
}

void StructuredIpm::initialize(const OcpQp& qp, OcpQpSolution& sol, bool warm_start) {
  const int n = qp.horizon();
  if (!warm_start) {
    // Dynamically feasible start: u = 0, x by forward simulation; pi = 0.
    sol.x[0] = qp.x0;
    for (int k = 0; k < n; ++k) {
      sol.u[idx(k)].setZero();
      sol.x[idx(k + 1)] = qp.b[idx(k)];
      sol.x[idx(k + 1)].noalias() += qp.A[idx(k)] * sol.x[idx(k)];
      sol.pi[idx(k)].setZero();
    }
  } else {
    sol.x[0] = qp.x0;
  }
  for (int k = 0; k <= n; ++k) {
    Stage& st = stages_[idx(k)];
    const std::size_t s = idx(k);
    if (qp.dims.ng[s] > 0) {
      st.gv.noalias() = qp.C[s] * sol.x[s];
      st.gv.noalias() += qp.D[s] * sol.u[s];
    }
    for (int j = 0; j < st.m; ++j) {
      const std::size_t jj = idx(j);
      const int i = st.index[jj];
      const double v = st.kind[jj] == Kind::x ? sol.x[s][i] : (st.kind[jj] == Kind::u ? sol.u[s][i] : st.gv[i]);
      const double gap = st.sigma[jj] * (v - st.bound[jj]);
      const bool soft = st.soft[jj] >= 0;
      // A soft side starts with the slack that makes its row feasible (plus a margin).
      st.xi[j] = soft ? std::max(kInitialSlack, kInitialSlack - gap) : 0.0;
      st.s[j] = std::max(gap + st.xi[j], kInitialSlack);
      // Every pair starts on the central path at mu = kInitialComplementarity.
      double lam = kInitialComplementarity / st.s[j];
      // eta from the slack's stationarity (Z xi + z - lam - eta = 0) at the start: with a
      // high price (z = 1e3 and more) a start at eta = 1 leaves a dual residual of z
      // that the iterations close only slowly (the iteration limit on a loose row).
      st.eta[j] = soft ? std::max(st.zz[j] * st.xi[j] + st.z[j] - lam, 1.0) : 0.0;
      if (warm_start) {
        const double prev = st.sigma[jj] > 0
                                ? (st.kind[jj] == Kind::x   ? sol.lam_lbx[s][i]
                                   : st.kind[jj] == Kind::u ? sol.lam_lbu[s][i]
                                                            : sol.lam_lg[s][i])
                                : (st.kind[jj] == Kind::x   ? sol.lam_ubx[s][i]
                                   : st.kind[jj] == Kind::u ? sol.lam_ubu[s][i]
                                                            : sol.lam_ug[s][i]);
        st.s[j] = std::max(gap + st.xi[j], kWarmFloor);
        lam = std::max(prev, kWarmFloor);
        if (soft) {
          const auto e = static_cast<Eigen::Index>(st.soft[jj]);
          st.xi[j] = std::max(st.sigma[jj] > 0 ? sol.sl[s][e] : sol.su[s][e], kWarmFloor);
          st.eta[j] = std::max(st.sigma[jj] > 0 ? sol.lam_sl[s][e] : sol.lam_su[s][e], kWarmFloor);
          st.s[j] = std::max(gap + st.xi[j], kWarmFloor);
        }
      }
      st.lam[j] = lam;
    }
  }
}

double StructuredIpm::residuals(const OcpQp& qp, const OcpQpSolution& sol) {
  // Returns mu; fills rdx_, rdu_, rp_, and each stage's rs.
  const int n = qp.horizon();
  double comp = 0.0;
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = idx(k);
    Stage& st = stages_[s];
    Eigen::VectorXd& rx = rdx_[s];
    Eigen::VectorXd& ru = rdu_[s];
    rx = qp.q[s];
    core::gemv_n(rx, qp.Q[s], sol.x[s], true);
    core::gemv_t(rx, qp.S[s], sol.u[s], true);
    ru = qp.r[s];
    core::gemv_n(ru, qp.S[s], sol.x[s], true);
    core::gemv_n(ru, qp.R[s], sol.u[s], true);
    if (k < n) {
      core::gemv_t(rx, qp.A[s], sol.pi[s], true);
      core::gemv_t(ru, qp.B[s], sol.pi[s], true);
      rp_[s] = qp.b[s];
      core::gemv_n(rp_[s], qp.A[s], sol.x[s], true);
      core::gemv_n(rp_[s], qp.B[s], sol.u[s], true);
      rp_[s] -= sol.x[s + 1];
    }
    if (k > 0) rx -= sol.pi[s - 1];
    const int ng = qp.dims.ng[s];
    if (ng > 0) {
      st.gv.noalias() = qp.C[s] * sol.x[s];
      st.gv.noalias() += qp.D[s] * sol.u[s];
      st.gr.setZero();
    }
    for (int j = 0; j < st.m; ++j) {
      const std::size_t jj = idx(j);
      const int i = st.index[jj];
      const double sl = st.sigma[jj] * st.lam[j];
      double v = 0.0;
      switch (st.kind[jj]) {
        case Kind::x:
          v = sol.x[s][i];
          rx[i] -= sl;
          break;
        case Kind::u:
          v = sol.u[s][i];
          ru[i] -= sl;
          break;
        case Kind::g:
          v = st.gv[i];
          st.gr[i] += sl;
          break;
      }
      st.rs[j] = st.s[j] - st.sigma[jj] * (v - st.bound[jj]) - st.xi[j];
      comp += st.s[j] * st.lam[j];
      if (st.soft[jj] >= 0) {
        st.rxi[j] = st.zz[j] * st.xi[j] + st.z[j] - st.lam[j] - st.eta[j];
        comp += st.xi[j] * st.eta[j];
      }
    }
    if (ng > 0) {
      rx.noalias() -= qp.C[s].transpose() * st.gr;
      ru.noalias() -= qp.D[s].transpose() * st.gr;
    }
  }
  return total_m_ > 0 ? comp / (total_m_ + total_soft_) : 0.0;
}

void StructuredIpm::build_newton(const OcpQp& qp, double sigma_mu, bool corrector) {
  // The barrier-augmented LQ problem: Hessian H + G^T W G, gradient
  // r_d - G^T t with t_j = sigma_j (-rc_j + lam_j rs_j) / s_j.
  const int n = qp.horizon();
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = idx(k);
    Stage& st = stages_[s];
    Eigen::VectorXd& gq = riccati_.q[s];
    Eigen::VectorXd& gu = riccati_.r[s];
    gq = rdx_[s];
    gu = rdu_[s];
    if (k < n) riccati_.b[s] = rp_[s];
    if (!corrector) {
      riccati_.Q[s] = qp.Q[s];
      riccati_.S[s] = qp.S[s];
      riccati_.R[s] = qp.R[s];
    }
    const int ng = qp.dims.ng[s];
    if (ng > 0) {
      st.gw.setZero();
      st.gr.setZero();
    }
    for (int j = 0; j < st.m; ++j) {
      const std::size_t jj = idx(j);
      const int i = st.index[jj];
      // rc: predictor s*lam; corrector s*lam + ds_aff*dlam_aff - sigma*mu.
      const double rc = corrector ? st.s[j] * st.lam[j] + st.ds[j] * st.dlam[j] - sigma_mu : st.s[j] * st.lam[j];
      st.rc[j] = rc;
      double w = st.lam[j] / st.s[j];
      double t = st.sigma[jj] * (-rc + st.lam[j] * st.rs[j]) / st.s[j];
      if (st.soft[jj] >= 0) {
        // Eliminate (dxi, deta): (zz + eta/xi + w) dxi = gg - w (sigma dv - rs).
        const double rcxi = corrector ? st.xi[j] * st.eta[j] + st.dxi[j] * st.deta[j] - sigma_mu : st.xi[j] * st.eta[j];
        st.rcxi[j] = rcxi;
        const double wxi = st.zz[j] + st.eta[j] / st.xi[j];
        st.dd[j] = wxi + w;
        st.gg[j] = -st.rxi[j] - rc / st.s[j] - rcxi / st.xi[j];
        t = st.sigma[jj] * (-rc / st.s[j] + w * st.rs[j] * wxi / st.dd[j] - w * st.gg[j] / st.dd[j]);
        w = w * wxi / st.dd[j];
      }
      switch (st.kind[jj]) {
        case Kind::x:
          if (!corrector) riccati_.Q[s](i, i) += w;
          gq[i] -= t;
          break;
        case Kind::u:
          if (!corrector) riccati_.R[s](i, i) += w;
          gu[i] -= t;
          break;
        case Kind::g:
          st.gw[i] += w;
          st.gr[i] += t;
          break;
      }
    }
    if (ng > 0) {
      gq.noalias() -= qp.C[s].transpose() * st.gr;
      gu.noalias() -= qp.D[s].transpose() * st.gr;
      if (!corrector) {
        st.wc.noalias() = st.gw.asDiagonal() * qp.C[s];
        st.wd.noalias() = st.gw.asDiagonal() * qp.D[s];
        riccati_.Q[s].noalias() += qp.C[s].transpose() * st.wc;
        riccati_.S[s].noalias() += qp.D[s].transpose() * st.wc;
        riccati_.R[s].noalias() += qp.D[s].transpose() * st.wd;
      }
    }
  }
}

void StructuredIpm::recover_steps(const OcpQp& qp) {
  for (int k = 0; k <= qp.horizon(); ++k) {
    const std::size_t s = idx(k);
    Stage& st = stages_[s];
    if (qp.dims.ng[s] > 0) {
      st.gv.noalias() = qp.C[s] * dx_[s];
      st.gv.noalias() += qp.D[s] * du_[s];
    }
    for (int j = 0; j < st.m; ++j) {
      const std::size_t jj = idx(j);
      const int i = st.index[jj];
      const double dv = st.kind[jj] == Kind::x ? dx_[s][i] : (st.kind[jj] == Kind::u ? du_[s][i] : st.gv[i]);
      if (st.soft[jj] >= 0) {
        const double w = st.lam[j] / st.s[j];
        st.dxi[j] = (st.gg[j] - w * (st.sigma[jj] * dv - st.rs[j])) / st.dd[j];
        st.deta[j] = (-st.rcxi[j] - st.eta[j] * st.dxi[j]) / st.xi[j];
      } else {
        st.dxi[j] = st.deta[j] = 0.0;
      }
      st.ds[j] = st.sigma[jj] * dv + st.dxi[j] - st.rs[j];
      st.dlam[j] = (-st.rc[j] - st.lam[j] * st.ds[j]) / st.s[j];
    }
  }
}

double StructuredIpm::max_step() const {
  double alpha = 1.0;
  for (const Stage& st : stages_) {
    for (int j = 0; j < st.m; ++j) {
      if (st.ds[j] < 0.0) alpha = std::min(alpha, -st.s[j] / st.ds[j]);
      if (st.dlam[j] < 0.0) alpha = std::min(alpha, -st.lam[j] / st.dlam[j]);
      if (st.soft[idx(j)] >= 0) {
        if (st.dxi[j] < 0.0) alpha = std::min(alpha, -st.xi[j] / st.dxi[j]);
        if (st.deta[j] < 0.0) alpha = std::min(alpha, -st.eta[j] / st.deta[j]);
      }
    }
  }
  return alpha;
}

void StructuredIpm::write_multipliers(OcpQpSolution& sol) const {
  for (int k = 0; k <= dims_.horizon(); ++k) {
    const std::size_t s = idx(k);
    for (auto* v : {&sol.lam_lbx[s], &sol.lam_ubx[s], &sol.lam_lbu[s], &sol.lam_ubu[s], &sol.lam_lg[s], &sol.lam_ug[s],
                    &sol.sl[s], &sol.su[s], &sol.lam_sl[s], &sol.lam_su[s]})
      v->setZero();
    const Stage& st = stages_[s];
    for (int j = 0; j < st.m; ++j) {
      const std::size_t jj = idx(j);
      const bool lower = st.sigma[jj] > 0;
      Eigen::VectorXd* target = nullptr;
      switch (st.kind[jj]) {
        case Kind::x: target = lower ? &sol.lam_lbx[s] : &sol.lam_ubx[s]; break;
        case Kind::u: target = lower ? &sol.lam_lbu[s] : &sol.lam_ubu[s]; break;
        case Kind::g: target = lower ? &sol.lam_lg[s] : &sol.lam_ug[s]; break;
      }
      (*target)[st.index[jj]] = st.lam[j];
      if (st.soft[jj] >= 0) {
        const auto e = static_cast<Eigen::Index>(st.soft[jj]);
        (lower ? sol.sl[s] : sol.su[s])[e] = st.xi[j];
        (lower ? sol.lam_sl[s] : sol.lam_su[s])[e] = st.eta[j];
      }
    }
  }
}

QpStats StructuredIpm::solve(const OcpQp& qp, OcpQpSolution& sol, bool warm_start) {
  QpStats stats;
  if (!(qp.dims == dims_)) {
    stats.status = core::StatusCode::invalid_input;
    stats.message = "QP dimensions differ from setup()";
    return stats;
  }
  if (!all_finite(qp)) {
    stats.status = core::StatusCode::nan_detected;
    stats.message = "non-finite QP data";
    return stats;
  }
  if (!qp.dims.ns.empty() && !qp.soft_rows_error().empty()) {
    stats.status = core::StatusCode::invalid_input;
    stats.message = "inconsistent soft rows (OcpQp::soft_rows_error names the entry)";
    return stats;
  }
  for (int k = 0; k <= qp.horizon(); ++k) {
    const std::size_t s = idx(k);
    if ((k > 0 && (qp.lbx[s].array() > qp.ubx[s].array()).any()) || (qp.lbu[s].array() > qp.ubu[s].array()).any() ||
        (qp.lg[s].array() > qp.ug[s].array()).any()) {
      stats.status = core::StatusCode::qp_infeasible;
      stats.message = "a lower bound exceeds its upper bound";
      return stats;
    }
    // lower == upper leaves the barrier no interior: not supported (yet) rather
    // than a slow divergence.
    if ((k > 0 && (qp.lbx[s].array() == qp.ubx[s].array()).any()) || (qp.lbu[s].array() == qp.ubu[s].array()).any() ||
        (qp.lg[s].array() == qp.ug[s].array()).any()) {
      stats.status = core::StatusCode::invalid_input;
      stats.message = "equality bounds or rows (lower == upper) are not supported by the interior point method";
      return stats;
    }
  }
  collect_constraints(qp);
  initialize(qp, sol, warm_start);
  const int n = qp.horizon();
  const double tol = options_.tolerance;
  // Stationarity and complementarity: the absolute tolerances, floored at what
  // double precision can reach on this QP's gradients (multipliers scale with the
  // cost): 1e-12 and 1e-14 of kkt_scale, above the defaults only when |q|, |r| exceed
  // 100 and 1e5 (a 1e-11 floor cost the formation's QPs a tenfold duality gap).
  const double scale = kkt_scale(qp);
  const double stat_tol = std::max(tol, kStationarityFloor * scale);
  const double comp_tol = std::max(options_.complementarity_tolerance, kComplementarityFloor * scale);
  stats.status = core::StatusCode::max_iterations;
  stats.message = "iteration limit reached";
  for (int it = 0;; ++it) {
    const double mu = residuals(qp, sol);
    double stat = 0.0, eq = 0.0, slack = 0.0, lam_max = 0.0, comp_max = 0.0;
    for (int k = 0; k <= n; ++k) {
      if (k > 0) stat = std::max(stat, rdx_[idx(k)].lpNorm<Eigen::Infinity>());
      if (rdu_[idx(k)].size() > 0) stat = std::max(stat, rdu_[idx(k)].lpNorm<Eigen::Infinity>());
      if (k < n) eq = std::max(eq, rp_[idx(k)].lpNorm<Eigen::Infinity>());
      const Stage& st = stages_[idx(k)];
      if (st.m > 0) {
        slack = std::max(slack, st.rs.head(st.m).lpNorm<Eigen::Infinity>());
        lam_max = std::max(lam_max, st.lam.head(st.m).maxCoeff());
        comp_max = std::max(comp_max, (st.lam.head(st.m).array() * st.s.head(st.m).array()).maxCoeff());
        for (int j = 0; j < st.m; ++j) {
          if (st.soft[idx(j)] < 0) continue;
          stat = std::max(stat, std::abs(st.rxi[j]));
          comp_max = std::max(comp_max, st.xi[j] * st.eta[j]);
        }
      }
    }
    stats.iterations = it;
    if (!std::isfinite(mu + stat + eq + slack)) {
      stats.status = core::StatusCode::nan_detected;
      stats.message = "non-finite iterate";
      break;
    }
    if (stat <= stat_tol && eq <= tol && slack <= tol && comp_max <= comp_tol) {
      stats.status = core::StatusCode::success;
      stats.message = "converged";
      break;
    }
    if (lam_max > kDivergedMultiplier * scale) {
      stats.status = core::StatusCode::qp_infeasible;
      stats.message = "multipliers diverge: the constraints are inconsistent";
      break;
    }
    if (past_deadline()) {
      stats.status = core::StatusCode::timeout;
      stats.message = "deadline reached";
      break;
    }
    if (it >= options_.max_iterations) {
      if (eq > std::sqrt(tol) || slack > std::sqrt(tol)) {
        stats.status = core::StatusCode::qp_infeasible;
        stats.message = "no feasible point found within the iteration limit";
      }
      break;
    }
    // Predictor.
    build_newton(qp, 0.0, false);
    if (!riccati_.factorize(qp)) {
      stats.status = core::StatusCode::qp_numerical_failure;
      stats.message = "Riccati factorization failed (reduced Hessian not positive definite)";
      break;
    }
    riccati_.backward_vectors(qp);
    riccati_.forward(qp, zero_x0_, dx_, du_, &dpi_);
    recover_steps(qp);
    double alpha = max_step();
    if (total_m_ > 0) {
      double mu_aff = 0.0;
      for (const Stage& st : stages_)
        for (int j = 0; j < st.m; ++j) {
          mu_aff += (st.s[j] + alpha * st.ds[j]) * (st.lam[j] + alpha * st.dlam[j]);
          if (st.soft[idx(j)] >= 0) mu_aff += (st.xi[j] + alpha * st.dxi[j]) * (st.eta[j] + alpha * st.deta[j]);
        }
      mu_aff /= total_m_ + total_soft_;
      const double centering = std::pow(mu_aff / mu, 3);
      // Corrector (same factorization).
      // Aiming below the complementarity tolerance only ill-conditions the
      // barrier weights (lam / s) without improving the answer.
      build_newton(qp, std::max(centering * mu, 0.1 * comp_tol), true);
      riccati_.backward_vectors(qp);
      riccati_.forward(qp, zero_x0_, dx_, du_, &dpi_);
      recover_steps(qp);
      alpha = std::min(1.0, kFractionToBoundary * max_step());
    }
    for (int k = 0; k <= n; ++k) {
      const std::size_t s = idx(k);
      sol.x[s] += alpha * dx_[s];
      sol.u[s] += alpha * du_[s];
      if (k < n) sol.pi[s] += alpha * dpi_[s];
      Stage& st = stages_[s];
      for (int j = 0; j < st.m; ++j) {
        st.s[j] += alpha * st.ds[j];
        st.lam[j] += alpha * st.dlam[j];
        if (st.soft[idx(j)] >= 0) {
          st.xi[j] += alpha * st.dxi[j];
          st.eta[j] += alpha * st.deta[j];
        }
      }
    }
  }
  write_multipliers(sol);
  if (report_kkt_) {
    stats.objective = objective(qp, sol);
    stats.kkt = kkt_residuals(qp, sol);
  }
  return stats;
}

}  // namespace ocplab::qp
