#include "backends/qp/active_set_riccati.hpp"

#include <Eigen/Cholesky>
#include <algorithm>

#include "backends/qp/dense_kernels.hpp"

namespace ocplab::qp {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }

/// In-place Cholesky of the leading n x n block; false when not positive definite.
bool cholesky(Eigen::Ref<Eigen::MatrixXd> a) {
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(a);
  return llt.info() == Eigen::Success;
}
}  // namespace

void ActiveSetRiccati::setup(const OcpQpDims& dims) {
  dims.validate();
  dims_ = dims;
  const int n = dims.horizon();
  st_.assign(idx(n + 1), Stage{});
  rows_.assign(idx(n + 1), {});
  count_.assign(idx(n + 1), 0);
  nu_.assign(idx(n + 1), Eigen::VectorXd());
  int max_nu = 0;
  for (int k = 0; k <= n; ++k) {
    const int nx = dims.nx[idx(k)], nu = dims.nu[idx(k)], ng = dims.ng[idx(k)];
    const int nx1 = k < n ? dims.nx[idx(k + 1)] : 0;
    max_nu = std::max(max_nu, nu);
    Stage& s = st_[idx(k)];
    s.mx = Eigen::MatrixXd::Zero(nu, nx);
    s.mu = Eigen::MatrixXd::Zero(nu, nu);
    s.m = Eigen::VectorXd::Zero(nu);
    s.own_index.assign(idx(nu), -1);
    s.next_index.assign(idx(nu), -1);
    s.cs = Eigen::MatrixXd::Zero(nx + ng, nx);
    s.gs = Eigen::VectorXd::Zero(nx + ng);
    s.state_index.assign(idx(nx + ng), -1);
    s.P = Eigen::MatrixXd::Zero(nx, nx);
    s.p = Eigen::VectorXd::Zero(nx);
    s.K = Eigen::MatrixXd::Zero(nu, nx);
    s.kv = Eigen::VectorXd::Zero(nu);
    s.Hux = Eigen::MatrixXd::Zero(nu, nx);
    s.Huu = s.L = Eigen::MatrixXd::Zero(nu, nu);
    s.PA = Eigen::MatrixXd::Zero(nx1, nx);
    s.PB = Eigen::MatrixXd::Zero(nx1, nu);
    s.W = Eigen::MatrixXd::Zero(nu, nu);
    s.Sc = Eigen::MatrixXd::Zero(nu, nu);
    s.Nx = Eigen::MatrixXd::Zero(nu, nx);
    s.T = Eigen::MatrixXd::Zero(nu, nx);
    s.nv = Eigen::VectorXd::Zero(nu);
    s.hu = Eigen::VectorXd::Zero(nu);
    s.t1 = Eigen::VectorXd::Zero(nx1);
    rows_[idx(k)].resize(idx(nx + nu + ng));
    nu_[idx(k)] = Eigen::VectorXd::Zero(nx + nu + ng);
  }
  gu_ = Eigen::VectorXd::Zero(max_nu);
}

void ActiveSetRiccati::clear() { std::fill(count_.begin(), count_.end(), 0); }

bool ActiveSetRiccati::add(int k, const ActiveRow& row) {
  std::vector<ActiveRow>& r = rows_[idx(k)];
  int& c = count_[idx(k)];
  if (c >= static_cast<int>(r.size())) return false;
  r[idx(c++)] = row;
  return true;
}

bool ActiveSetRiccati::factorize(const OcpQp& qp) {
  const int n = dims_.horizon();
  // Classify the rows of every stage: input part (eliminated here) or state-only (carried back).
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[idx(k)];
    s.stacked = 0;
    s.state_rows = 0;
    const int nu = dims_.nu[idx(k)];
    for (int i = 0; i < count_[idx(k)]; ++i) {
      const ActiveRow& r = rows_[idx(k)][idx(i)];
      const bool has_input = r.kind == RowKind::u || (r.kind == RowKind::g && nu > 0 && !qp.D[idx(k)].row(r.index).isZero(0.0));
      if (has_input) {
        if (s.stacked >= nu) return false;  // more input rows than inputs
        const int j = s.stacked++;
        if (r.kind == RowKind::u) {
          s.mx.row(j).setZero();
          s.mu.row(j).setZero();
          s.mu(j, r.index) = 1.0;
        } else {
          s.mx.row(j) = qp.C[idx(k)].row(r.index);
          s.mu.row(j) = qp.D[idx(k)].row(r.index);
        }
        s.m[j] = r.value;
        s.own_index[idx(j)] = i;
        s.next_index[idx(j)] = -1;
      } else if (k > 0) {
        const int j = s.state_rows++;
        if (r.kind == RowKind::x) {
          s.cs.row(j).setZero();
          s.cs(j, r.index) = 1.0;
        } else {
          s.cs.row(j) = qp.C[idx(k)].row(r.index);
        }
        s.gs[j] = r.value;
        s.state_index[idx(j)] = i;
      }
    }
  }
  Stage& last = st_[idx(n)];
  last.P = qp.Q[idx(n)];
  last.p = qp.q[idx(n)];
  for (int k = n - 1; k >= 0; --k) {
    Stage& s = st_[idx(k)];
    const Stage& nx1 = st_[idx(k + 1)];
    const Eigen::MatrixXd& A = qp.A[idx(k)];
    const Eigen::MatrixXd& B = qp.B[idx(k)];
    const int nu = dims_.nu[idx(k)];
    // The state rows of k+1 through the dynamics.
    for (int j = 0; j < nx1.state_rows; ++j) {
      if (s.stacked >= nu) return false;
      const int r = s.stacked++;
      s.mx.row(r).noalias() = nx1.cs.row(j) * A;
      s.mu.row(r).noalias() = nx1.cs.row(j) * B;
      s.m[r] = nx1.gs[j] - nx1.cs.row(j).dot(qp.b[idx(k)]);
      s.own_index[idx(r)] = -1;
      s.next_index[idx(r)] = nx1.state_index[idx(j)];
    }
    // Q-function.
    s.PA.noalias() = nx1.P * A;
    s.PB.noalias() = nx1.P * B;
    s.Huu = qp.R[idx(k)];
    s.Huu.noalias() += B.transpose() * s.PB;
    s.Hux = qp.S[idx(k)];
    s.Hux.noalias() += B.transpose() * s.PA;
    s.t1 = nx1.p;
    s.t1.noalias() += nx1.P * qp.b[idx(k)];
    s.hu = qp.r[idx(k)];
    s.hu.noalias() += B.transpose() * s.t1;
    s.L = s.Huu;
    if (!cholesky(s.L)) return false;
    const auto chol = s.L.triangularView<Eigen::Lower>();
    // Unconstrained laws.
    s.K = -s.Hux;
    if (s.K.cols() > 0) {
      chol.solveInPlace(s.K);
      chol.adjoint().solveInPlace(s.K);
    }
    s.kv = -s.hu;
    chol.solveInPlace(s.kv);
    chol.adjoint().solveInPlace(s.kv);
    const int r = s.stacked;
    if (r > 0) {
      // W = Huu^-1 Mu^T, Sc = Mu W; nu = Sc^-1 ((Mu K + Mx) x + Mu k - m); u -= W nu.
      auto W = s.W.leftCols(r);
      W = s.mu.topRows(r).transpose();
      chol.solveInPlace(W);
      chol.adjoint().solveInPlace(W);
      auto Sc = s.Sc.topLeftCorner(r, r);
      Sc.noalias() = s.mu.topRows(r) * W;
      if (!cholesky(Sc)) return false;  // the stacked rows are dependent
      const auto schol = Sc.triangularView<Eigen::Lower>();
      auto Nx = s.Nx.topRows(r);
      Nx = s.mx.topRows(r);
      Nx.noalias() += s.mu.topRows(r) * s.K;
      schol.solveInPlace(Nx);
      schol.adjoint().solveInPlace(Nx);
      auto nv = s.nv.head(r);
      nv = -s.m.head(r);
      nv.noalias() += s.mu.topRows(r) * s.kv;
      schol.solveInPlace(nv);
      schol.adjoint().solveInPlace(nv);
      s.K.noalias() -= W * Nx;
      s.kv.noalias() -= W * nv;
    }
    // V_k(x) = Q(x, K x + k):  P = Hxx + Hux^T K + K^T Hux + K^T Huu K.
    if (s.P.size() > 0) {
      s.P = qp.Q[idx(k)];
      s.P.noalias() += A.transpose() * s.PA;
      s.T.noalias() = s.Huu * s.K;
      s.T += s.Hux;  // Hux + Huu K
      s.P.noalias() += s.Hux.transpose() * s.K;
      s.P.noalias() += s.K.transpose() * s.T;
      symmetrize(s.P);
      // p = hx + K^T hu + Hux^T k + K^T Huu k = hx + Hux^T k + K^T (hu + Huu k)
      s.p = qp.q[idx(k)];
      s.p.noalias() += A.transpose() * s.t1;
      s.p.noalias() += s.Hux.transpose() * s.kv;
      auto g = gu_.head(nu);
      g = s.hu;
      g.noalias() += s.Huu * s.kv;
      s.p.noalias() += s.K.transpose() * g;
    }
  }
  return true;
}

void ActiveSetRiccati::forward(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution& sol) {
  const int n = dims_.horizon();
  for (auto& v : nu_) v.setZero();
  sol.x[0] = x0;
  for (int k = 0; k < n; ++k) {
    const std::size_t s = idx(k);
    Stage& st = st_[s];
    sol.u[s] = st.kv;
    sol.u[s].noalias() += st.K * sol.x[s];
    sol.x[s + 1] = qp.b[s];
    sol.x[s + 1].noalias() += qp.A[s] * sol.x[s];
    sol.x[s + 1].noalias() += qp.B[s] * sol.u[s];
    for (int j = 0; j < st.stacked; ++j) {
      const double v = st.Nx.row(j).dot(sol.x[s]) + st.nv[j];
      if (st.own_index[idx(j)] >= 0) nu_[s][st.own_index[idx(j)]] = v;
      if (st.next_index[idx(j)] >= 0) nu_[s + 1][st.next_index[idx(j)]] = v;
    }
  }
  for (int k = 0; k < n; ++k) {
    const std::size_t s = idx(k);
    const Stage& next = st_[s + 1];
    sol.pi[s] = next.p;
    sol.pi[s].noalias() += next.P * sol.x[s + 1];
    for (int j = 0; j < next.state_rows; ++j) sol.pi[s] += nu_[s + 1][next.state_index[idx(j)]] * next.cs.row(j).transpose();
  }
}

}  // namespace ocplab::qp
