#include "backends/qp/ocp_qp.hpp"

#include <algorithm>
#include <cmath>

#include "core/validation.hpp"

namespace ocplab::qp {
namespace {

std::size_t idx(int k) { return static_cast<std::size_t>(k); }

template <class V>
void resize_vectors(std::vector<V>& v, int count) {
  v.resize(static_cast<std::size_t>(std::max(count, 0)));
}

/// Walks a stage's soft rows in increasing row order: the slacks of row r (0 when hard).
struct SoftCursor {
  const std::vector<int>* rows = nullptr;
  const Eigen::VectorXd* sl = nullptr;
  const Eigen::VectorXd* su = nullptr;
  std::size_t next = 0;
  std::pair<double, double> at(int r) {
    if (rows == nullptr || next >= rows->size() || (*rows)[next] != r) return {0.0, 0.0};
    const auto j = static_cast<Eigen::Index>(next++);
    return {(*sl)[j], (*su)[j]};
  }
};

/// One row v with bounds [lb - sl, ub + su]: its multipliers' gradient term, violation and complementarity.
void row_terms(double v, double lb, double ub, double lam_lb, double lam_ub, std::pair<double, double> slack,
               double& grad, KktResiduals& res) {
  if (std::isfinite(lb)) {
    grad -= lam_lb;
    const double gap = v - lb + slack.first;
    res.inequality = std::max(res.inequality, -gap);
    res.complementarity = std::max({res.complementarity, std::abs(lam_lb * gap), -lam_lb});
  }
  if (std::isfinite(ub)) {
    grad += lam_ub;
    const double gap = ub + slack.second - v;
    res.inequality = std::max(res.inequality, -gap);
    res.complementarity = std::max({res.complementarity, std::abs(lam_ub * gap), -lam_ub});
  }
}

/// Adds the bound terms of a box-bounded vector (rows offset.. of the stage).
void box_terms(const Eigen::VectorXd& v, const Eigen::VectorXd& lb, const Eigen::VectorXd& ub,
               const Eigen::VectorXd& lam_lb, const Eigen::VectorXd& lam_ub, Eigen::Ref<Eigen::VectorXd> grad,
               KktResiduals& res, SoftCursor& soft, int offset) {
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    row_terms(v[i], lb[i], ub[i], lam_lb[i], lam_ub[i], soft.at(offset + static_cast<int>(i)), grad[i], res);
  }
}

/// The slacks' own conditions: stationarity zl + Zl sl - lam_lb - lam_sl = 0 (and upper),
/// sl >= 0, lam_sl >= 0, lam_sl sl = 0; sides with an infinite bound are not checked.
void slack_terms(const OcpQp& qp, const OcpQpSolution& sol, std::size_t s, KktResiduals& res) {
  for (std::size_t j = 0; j < qp.idxs[s].size(); ++j) {
    const auto e = static_cast<Eigen::Index>(j);
    const auto [lb, ub, lam_lb, lam_ub] = row_sides(qp, sol, static_cast<int>(s), qp.idxs[s][j]);
    const auto side = [&](double bound, double slack, double lam_row, double lam_slack, double z, double zz) {
      if (!std::isfinite(bound)) return;
      res.stationarity = std::max(res.stationarity, std::abs(z + zz * slack - lam_row - lam_slack));
      res.inequality = std::max(res.inequality, -slack);
      res.complementarity = std::max({res.complementarity, std::abs(lam_slack * slack), -lam_slack});
    };
    side(lb, sol.sl[s][e], lam_lb, sol.lam_sl[s][e], qp.zl[s][e], qp.Zl[s][e]);
    side(ub, sol.su[s][e], lam_ub, sol.lam_su[s][e], qp.zu[s][e], qp.Zu[s][e]);
  }
}

bool finite_or_inf(const Eigen::VectorXd& v) {
  return std::none_of(v.data(), v.data() + v.size(), [](double d) { return std::isnan(d); });
}

}  // namespace

OcpQpDims OcpQpDims::uniform(int horizon, int nx, int nu, int ng, int ng0) {
  OcpQpDims d;
  d.nx.assign(idx(horizon + 1), nx);
  d.nu.assign(idx(horizon + 1), nu);
  d.nu.back() = 0;
  d.ng.assign(idx(horizon + 1), ng);
  d.ng.front() = ng0;
  return d;
}

void OcpQpDims::validate() const {
  if (nx.size() < 2) throw core::ValidationError("qp.dims.nx", "need at least two stages (N >= 1)");
  if (nu.size() != nx.size() || ng.size() != nx.size())
    throw core::ValidationError("qp.dims", "nx, nu and ng must have N + 1 entries each");
  if (!ns.empty() && ns.size() != nx.size())
    throw core::ValidationError("qp.dims.ns", "must have N + 1 entries (or none: no soft rows)");
  for (std::size_t k = 0; k < nx.size(); ++k) {
    const std::string at = "[" + std::to_string(k) + "]";
    if (nx[k] < 0) throw core::ValidationError("qp.dims.nx" + at, "must be >= 0");
    if (nu[k] < 0) throw core::ValidationError("qp.dims.nu" + at, "must be >= 0");
    if (ng[k] < 0) throw core::ValidationError("qp.dims.ng" + at, "must be >= 0");
    if (!ns.empty() && (ns[k] < 0 || ns[k] > nx[k] + nu[k] + ng[k]))
      throw core::ValidationError("qp.dims.ns" + at, "must be in [0, nx + nu + ng] (got " + std::to_string(ns[k]) + ")");
  }
  if (nu.back() != 0) throw core::ValidationError("qp.dims.nu[N]", "the last stage has no input (must be 0)");
}

void OcpQp::resize(const OcpQpDims& d) {
  d.validate();
  dims = d;
  const int n = d.horizon();
  x0 = Eigen::VectorXd::Zero(d.nx[0]);
  for (auto* v : {&A, &B}) resize_vectors(*v, n);
  resize_vectors(b, n);
  for (auto* v : {&Q, &S, &R, &C, &D}) resize_vectors(*v, n + 1);
  for (auto* v : {&q, &r, &lbx, &ubx, &lbu, &ubu, &lg, &ug, &zl, &zu, &Zl, &Zu}) resize_vectors(*v, n + 1);
  resize_vectors(idxs, n + 1);
  for (int k = 0; k <= n; ++k) {
    const int ns = d.soft(k);
    idxs[idx(k)].assign(idx(ns), -1);  // to be filled: -1 is rejected by soft_rows_error()
    zl[idx(k)] = zu[idx(k)] = Zl[idx(k)] = Zu[idx(k)] = Eigen::VectorXd::Zero(ns);
    const int nx = d.nx[idx(k)], nu = d.nu[idx(k)], ng = d.ng[idx(k)];
    if (k < n) {
      const int nx1 = d.nx[idx(k + 1)];
      A[idx(k)] = Eigen::MatrixXd::Zero(nx1, nx);
      B[idx(k)] = Eigen::MatrixXd::Zero(nx1, nu);
      b[idx(k)] = Eigen::VectorXd::Zero(nx1);
    }
    Q[idx(k)] = Eigen::MatrixXd::Zero(nx, nx);
    S[idx(k)] = Eigen::MatrixXd::Zero(nu, nx);
    R[idx(k)] = Eigen::MatrixXd::Zero(nu, nu);
    q[idx(k)] = Eigen::VectorXd::Zero(nx);
    r[idx(k)] = Eigen::VectorXd::Zero(nu);
    lbx[idx(k)] = Eigen::VectorXd::Constant(nx, -kInf);
    ubx[idx(k)] = Eigen::VectorXd::Constant(nx, kInf);
    lbu[idx(k)] = Eigen::VectorXd::Constant(nu, -kInf);
    ubu[idx(k)] = Eigen::VectorXd::Constant(nu, kInf);
    C[idx(k)] = Eigen::MatrixXd::Zero(ng, nx);
    D[idx(k)] = Eigen::MatrixXd::Zero(ng, nu);
    lg[idx(k)] = Eigen::VectorXd::Constant(ng, -kInf);
    ug[idx(k)] = Eigen::VectorXd::Constant(ng, kInf);
  }
}

void OcpQpSolution::resize(const OcpQpDims& d) {
  d.validate();
  const int n = d.horizon();
  for (auto* v : {&x, &u, &lam_lbx, &lam_ubx, &lam_lbu, &lam_ubu, &lam_lg, &lam_ug, &sl, &su, &lam_sl, &lam_su})
    resize_vectors(*v, n + 1);
  resize_vectors(pi, n);
  for (int k = 0; k <= n; ++k) {
    sl[idx(k)] = su[idx(k)] = lam_sl[idx(k)] = lam_su[idx(k)] = Eigen::VectorXd::Zero(d.soft(k));
    const int nx = d.nx[idx(k)], nu = d.nu[idx(k)], ng = d.ng[idx(k)];
    x[idx(k)] = lam_lbx[idx(k)] = lam_ubx[idx(k)] = Eigen::VectorXd::Zero(nx);
    u[idx(k)] = lam_lbu[idx(k)] = lam_ubu[idx(k)] = Eigen::VectorXd::Zero(nu);
    lam_lg[idx(k)] = lam_ug[idx(k)] = Eigen::VectorXd::Zero(ng);
    if (k < n) pi[idx(k)] = Eigen::VectorXd::Zero(d.nx[idx(k + 1)]);
  }
}

double KktResiduals::max() const { return std::max({stationarity, equality, inequality, complementarity}); }

KktResiduals kkt_residuals(const OcpQp& qp, const OcpQpSolution& sol) {
  KktResiduals res;
  const int n = qp.horizon();
  // Scratch: on the stack for the usual stage sizes; only a dense stage with more
  // than kStack rows (a condensed QP checked as one stage) takes it from the heap.
  constexpr int kStack = 256;
  double stack_buf[4 * kStack];
  int max_dim = 0;
  for (int k = 0; k <= n; ++k)
    max_dim = std::max({max_dim, qp.dims.nx[idx(k)], qp.dims.nu[idx(k)], qp.dims.ng[idx(k)]});
  std::vector<double> heap_buf;
  double* buf = stack_buf;
  if (max_dim > kStack) {
    heap_buf.resize(idx(4 * max_dim));
    buf = heap_buf.data();
  }
  const int stride = std::max(max_dim, kStack);
  double* gx_buf = buf;
  double* gu_buf = buf + stride;
  double* gv_buf = buf + 2 * stride;
  double* lg_buf = buf + 3 * stride;
  res.equality = (sol.x[0] - qp.x0).lpNorm<Eigen::Infinity>();
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = idx(k);
    const int nx = qp.dims.nx[s], nu = qp.dims.nu[s], ng = qp.dims.ng[s];
    Eigen::Map<Eigen::VectorXd> gx(gx_buf, nx), gu(gu_buf, nu), gv(gv_buf, ng), lgm(lg_buf, ng);
    gx.noalias() = qp.Q[s] * sol.x[s];
    gx.noalias() += qp.S[s].transpose() * sol.u[s];
    gx += qp.q[s];
    gu.noalias() = qp.S[s] * sol.x[s];
    gu.noalias() += qp.R[s] * sol.u[s];
    gu += qp.r[s];
    if (k < n) {
      gx.noalias() += qp.A[s].transpose() * sol.pi[s];
      gu.noalias() += qp.B[s].transpose() * sol.pi[s];
      double defect = 0.0;
      for (Eigen::Index i = 0; i < qp.b[s].size(); ++i) {
        const double v = qp.A[s].row(i).dot(sol.x[s]) + qp.B[s].row(i).dot(sol.u[s]) + qp.b[s][i] - sol.x[s + 1][i];
        defect = std::max(defect, std::abs(v));
      }
      res.equality = std::max(res.equality, defect);
    }
    SoftCursor soft;
    if (qp.dims.soft(k) > 0) soft = {&qp.idxs[s], &sol.sl[s], &sol.su[s]};
    if (k > 0) {
      gx -= sol.pi[s - 1];
      box_terms(sol.x[s], qp.lbx[s], qp.ubx[s], sol.lam_lbx[s], sol.lam_ubx[s], gx, res, soft, 0);
    }
    box_terms(sol.u[s], qp.lbu[s], qp.ubu[s], sol.lam_lbu[s], sol.lam_ubu[s], gu, res, soft, nx);
    if (ng > 0) {
      gv.noalias() = qp.C[s] * sol.x[s];
      gv.noalias() += qp.D[s] * sol.u[s];
      lgm.setZero();
      for (int i = 0; i < ng; ++i) {
        row_terms(gv[i], qp.lg[s][i], qp.ug[s][i], sol.lam_lg[s][i], sol.lam_ug[s][i], soft.at(nx + nu + i), lgm[i],
                  res);
      }
      gx.noalias() += qp.C[s].transpose() * lgm;
      gu.noalias() += qp.D[s].transpose() * lgm;
    }
    if (k > 0) res.stationarity = std::max(res.stationarity, gx.lpNorm<Eigen::Infinity>());
    if (nu > 0) res.stationarity = std::max(res.stationarity, gu.lpNorm<Eigen::Infinity>());
    if (qp.dims.soft(k) > 0) slack_terms(qp, sol, s, res);
  }
  return res;
}

double kkt_scale(const OcpQp& qp) {
  double scale = 1.0;
  for (int k = 0; k <= qp.horizon(); ++k) {
    const std::size_t s = idx(k);
    if (qp.q[s].size() > 0) scale = std::max(scale, qp.q[s].lpNorm<Eigen::Infinity>());
    if (qp.r[s].size() > 0) scale = std::max(scale, qp.r[s].lpNorm<Eigen::Infinity>());
  }
  return scale;
}

RowSides row_sides(const OcpQp& qp, const OcpQpSolution& sol, int k, int r) {
  const std::size_t s = idx(k);
  const int nx = qp.dims.nx[s], nu = qp.dims.nu[s];
  if (r < nx) return {qp.lbx[s][r], qp.ubx[s][r], sol.lam_lbx[s][r], sol.lam_ubx[s][r]};
  if (r < nx + nu) return {qp.lbu[s][r - nx], qp.ubu[s][r - nx], sol.lam_lbu[s][r - nx], sol.lam_ubu[s][r - nx]};
  const int i = r - nx - nu;
  return {qp.lg[s][i], qp.ug[s][i], sol.lam_lg[s][i], sol.lam_ug[s][i]};
}

double objective(const OcpQp& qp, const OcpQpSolution& sol) {
  double f = 0.0;
  for (int k = 0; k <= qp.horizon(); ++k) {
    const std::size_t s = idx(k);
    const auto& x = sol.x[s];
    const auto& u = sol.u[s];
    // Column by column: a matrix-vector product would need a temporary.
    for (Eigen::Index j = 0; j < x.size(); ++j) f += x[j] * (0.5 * qp.Q[s].col(j).dot(x) + qp.S[s].col(j).dot(u));
    for (Eigen::Index j = 0; j < u.size(); ++j) f += 0.5 * u[j] * qp.R[s].col(j).dot(u);
    f += qp.q[s].dot(x) + qp.r[s].dot(u);
    if (qp.dims.soft(k) > 0) {
      const auto& a = sol.sl[s];
      const auto& b = sol.su[s];
      f += qp.zl[s].dot(a) + qp.zu[s].dot(b) + 0.5 * (qp.Zl[s].cwiseProduct(a).dot(a) + qp.Zu[s].cwiseProduct(b).dot(b));
    }
  }
  return f;
}

bool all_finite(const OcpQp& qp) {
  auto finite = [](const auto& list) {
    return std::all_of(list.begin(), list.end(), [](const auto& m) { return m.allFinite(); });
  };
  auto no_nan = [](const auto& list) { return std::all_of(list.begin(), list.end(), finite_or_inf); };
  return qp.x0.allFinite() && finite(qp.A) && finite(qp.B) && finite(qp.b) && finite(qp.Q) && finite(qp.S) &&
         finite(qp.R) && finite(qp.q) && finite(qp.r) && finite(qp.C) && finite(qp.D) && no_nan(qp.lbx) &&
         no_nan(qp.ubx) && no_nan(qp.lbu) && no_nan(qp.ubu) && no_nan(qp.lg) && no_nan(qp.ug) && finite(qp.zl) &&
         finite(qp.zu) && finite(qp.Zl) && finite(qp.Zu);
}

std::string OcpQp::soft_rows_error() const {
  const int n = horizon();
  if (idxs.size() != static_cast<std::size_t>(n + 1)) return "idxs: must have N + 1 entries";
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = idx(k);
    const int ns = dims.soft(k), rows = dims.nx[s] + dims.nu[s] + dims.ng[s];
    const std::string at = "[" + std::to_string(k) + "]";
    if (static_cast<int>(idxs[s].size()) != ns) return "idxs" + at + ": must have ns = " + std::to_string(ns) + " entries";
    for (const auto* w : {&zl, &zu, &Zl, &Zu}) {
      if ((*w)[s].size() != ns) return "zl/zu/Zl/Zu" + at + ": must have ns = " + std::to_string(ns) + " entries";
    }
    for (int j = 0; j < ns; ++j) {
      const int r = idxs[s][idx(j)];
      const std::string e = at + "[" + std::to_string(j) + "]";
      if (r < 0 || r >= rows)
        return "idxs" + e + ": row " + std::to_string(r) + " out of range (stage has " + std::to_string(rows) + " rows)";
      if (k == 0 && r < dims.nx[s]) return "idxs" + e + ": stage 0 has no state bounds (x_0 is given)";
      if (j > 0 && r <= idxs[s][idx(j - 1)]) return "idxs" + e + ": rows must be strictly increasing";
      const auto i = static_cast<Eigen::Index>(j);
      const char* names[] = {"zl", "zu", "Zl", "Zu"};
      const Eigen::VectorXd* w[] = {&zl[s], &zu[s], &Zl[s], &Zu[s]};
      for (int t = 0; t < 4; ++t) {
        if (!((*w[t])[i] >= 0.0) || !std::isfinite((*w[t])[i]))
          return std::string(names[t]) + e + ": must be finite and >= 0 (got " + core::format_number((*w[t])[i]) + ")";
      }
    }
  }
  return "";
}

bool QpSolverOptions::is_valid(std::string* error) const {
  if (max_iterations < 1) {
    if (error) *error = "max_iterations must be >= 1";
    return false;
  }
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    if (error) *error = "tolerance must be positive and finite";
    return false;
  }
  if (!(complementarity_tolerance > 0.0) || !std::isfinite(complementarity_tolerance)) {
    if (error) *error = "complementarity_tolerance must be positive and finite";
    return false;
  }
  return true;
}

}  // namespace ocplab::qp
