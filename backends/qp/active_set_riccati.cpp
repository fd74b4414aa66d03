#include "backends/qp/active_set_riccati.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>

#include "core/dense_kernels.hpp"

namespace ocplab::qp {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }

constexpr double kRankThreshold = 1e-6;  // relative pivot size below which a stacked row is dependent
constexpr double kDependentRhs = 1e-8;    // a dependent row's right-hand side this small (relative) is consistent
constexpr double kConditionTolerance = 1e-9;  // on the conditions of x_0
constexpr double kWeakInput = 1e-6;  // a stacked row's free-input part below this (relative to its state part) is none

/// v = Q v for the Q of a Householder QR (reflectors applied last to first).
/// By hand: Eigen's HouseholderSequence allocates applying itself to a vector block.
void apply_q(const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr, Eigen::VectorXd& v) {
  const Eigen::MatrixXd& h = qr.matrixQR();
  const Eigen::Index rows = h.rows();
  for (Eigen::Index i = qr.hCoeffs().size() - 1; i >= 0; --i) {
    const auto ess = h.col(i).tail(rows - i - 1);
    auto tail = v.segment(i + 1, rows - i - 1);
    const double t = qr.hCoeffs()[i] * (v[i] + ess.dot(tail));
    v[i] -= t;
    tail.noalias() -= t * ess;
  }
}

/// m = Q^T m (reflectors first to last); w holds m.cols() entries.
void apply_qt(const Eigen::ColPivHouseholderQR<Eigen::MatrixXd>& qr, Eigen::MatrixXd& m, Eigen::VectorXd& w) {
  const Eigen::MatrixXd& h = qr.matrixQR();
  const Eigen::Index rows = h.rows(), cols = m.cols();
  auto wc = w.head(cols);
  for (Eigen::Index i = 0; i < qr.hCoeffs().size(); ++i) {
    const auto ess = h.col(i).tail(rows - i - 1);
    auto below = m.bottomRows(rows - i - 1);
    wc = m.row(i).transpose();
    wc.noalias() += below.transpose() * ess;
    wc *= qr.hCoeffs()[i];
    m.row(i) -= wc.transpose();
    below.noalias() -= ess * wc.transpose();
  }
}

/// In-place Cholesky of a; false when not positive definite.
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
  penalties_.assign(idx(n + 1), {});
  penalty_count_.assign(idx(n + 1), 0);
  nu_.assign(idx(n + 1), Eigen::VectorXd());
  int max_nu = 0;
  for (int k = 0; k <= n; ++k) {
    const int nx = dims.nx[idx(k)], nu = dims.nu[idx(k)], ng = dims.ng[idx(k)];
    const int nx1 = k < n ? dims.nx[idx(k + 1)] : 0;
    const int ng1 = k < n ? dims.ng[idx(k + 1)] : 0;
    max_nu = std::max(max_nu, nu);
    // State rows: the stage's own (nx + ng) and as many derived ones.
    const int scap = 2 * (nx + ng);
    // Stacked rows: own input rows (nu + ng) and the next stage's state rows.
    const int cap = k < n ? nu + ng + 2 * (nx1 + ng1) : 0;
    Stage& s = st_[idx(k)];
    s.mx = Eigen::MatrixXd::Zero(cap, nx);
    s.mu = s.mu0 = Eigen::MatrixXd::Zero(cap, nu);
    s.fixed.assign(idx(nu), -1);
    s.fixed_value = s.hum = s.gfix = Eigen::VectorXd::Zero(nu);
    s.Huxm = Eigen::MatrixXd::Zero(nu, nx);
    s.m = Eigen::VectorXd::Zero(cap);
    s.own_index.assign(idx(cap), -1);
    s.next_index.assign(idx(cap), -1);
    s.cs = Eigen::MatrixXd::Zero(scap, nx);
    s.gs = s.srnu = Eigen::VectorXd::Zero(scap);
    s.state_index.assign(idx(scap), -1);
    s.derived_t.assign(idx(scap), -1);
    s.depth.assign(idx(scap), 0);
    s.qr = Eigen::ColPivHouseholderQR<Eigen::MatrixXd>(cap, nu);
    s.qr.setThreshold(kRankThreshold);
    s.aug = Eigen::MatrixXd::Zero(cap, nu + nx + 1);
    s.qr2 = Eigen::ColPivHouseholderQR<Eigen::MatrixXd>(cap, nx);
    s.qr2.setThreshold(kRankThreshold);
    s.aug2 = Eigen::MatrixXd::Zero(cap, nx + 1);
    s.ws2 = Eigen::VectorXd::Zero(nx + 1);
    s.nut2 = Eigen::VectorXd::Zero(cap);
    s.nut = Eigen::VectorXd::Zero(cap);
    s.ws = Eigen::VectorXd::Zero(nu + nx + 1);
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
    penalties_[idx(k)].resize(idx(nx + nu + ng));
    nu_[idx(k)] = Eigen::VectorXd::Zero(nx + nu + ng);
  }
  gu_ = g0_ = t0_ = Eigen::VectorXd::Zero(max_nu);
  int max_nx = 0;
  for (int k = 0; k <= n; ++k) max_nx = std::max(max_nx, dims.nx[idx(k)]);
  base_ = Eigen::VectorXd::Zero(max_nx);
}

void ActiveSetRiccati::clear() {
  std::fill(count_.begin(), count_.end(), 0);
  std::fill(penalty_count_.begin(), penalty_count_.end(), 0);
}

bool ActiveSetRiccati::add_penalty(int k, const PenaltyRow& row) {
  std::vector<PenaltyRow>& r = penalties_[idx(k)];
  int& c = penalty_count_[idx(k)];
  if (c >= static_cast<int>(r.size())) return false;
  r[idx(c++)] = row;
  return true;
}

void ActiveSetRiccati::add_penalties(const OcpQp& qp, int k, Eigen::MatrixXd* hxx, Eigen::MatrixXd* hux,
                                     Eigen::MatrixXd* huu, Eigen::VectorXd* hx, Eigen::VectorXd* hu) const {
  const std::size_t s = idx(k);
  for (int j = 0; j < penalty_count_[s]; ++j) {
    const PenaltyRow& p = penalties_[s][idx(j)];
    switch (p.kind) {
      case RowKind::x:
        if (hxx) (*hxx)(p.index, p.index) += p.hess;
        if (hx) (*hx)[p.index] += p.grad;
        break;
      case RowKind::u:
        if (huu) (*huu)(p.index, p.index) += p.hess;
        if (hu) (*hu)[p.index] += p.grad;
        break;
      case RowKind::g: {
        const auto c = qp.C[s].row(p.index);
        if (hxx) hxx->noalias() += p.hess * c.transpose() * c;
        if (hx) *hx += p.grad * c.transpose();
        if (qp.dims.nu[s] > 0) {
          const auto d = qp.D[s].row(p.index);
          if (hux) hux->noalias() += p.hess * d.transpose() * c;
          if (huu) huu->noalias() += p.hess * d.transpose() * d;
          if (hu) *hu += p.grad * d.transpose();
        }
        break;
      }
    }
  }
}

bool ActiveSetRiccati::add(int k, const ActiveRow& row) {
  std::vector<ActiveRow>& r = rows_[idx(k)];
  int& c = count_[idx(k)];
  if (c >= static_cast<int>(r.size())) return false;
  r[idx(c++)] = row;
  return true;
}

bool ActiveSetRiccati::factorize(const OcpQp& qp) {
  const int n = dims_.horizon();
  dropped_ = 0;
  // Classify the rows of every stage: input part (eliminated here) or state-only (carried back).
  for (int k = 0; k <= n; ++k) {
    Stage& s = st_[idx(k)];
    s.stacked = 0;
    s.state_rows = 0;
    s.degenerate = false;
    const int nu = dims_.nu[idx(k)];
    std::fill(s.fixed.begin(), s.fixed.end(), -1);
    s.nfixed = 0;
    for (int i = 0; i < count_[idx(k)]; ++i) {
      const ActiveRow& r = rows_[idx(k)][idx(i)];
      if (r.kind == RowKind::u) {
        // An input on its bound: fixed, eliminated from the stage's Q-function.
        if (s.fixed[idx(r.index)] >= 0) return false;  // two rows on one input
        s.fixed[idx(r.index)] = i;
        s.fixed_value[r.index] = r.value;
        ++s.nfixed;
        continue;
      }
      const bool has_input = r.kind == RowKind::g && nu > 0 && !qp.D[idx(k)].row(r.index).isZero(0.0);
      if (has_input) {
        if (s.stacked >= s.mu.rows()) return false;
        const int j = s.stacked++;
        s.mx.row(j) = qp.C[idx(k)].row(r.index);
        s.mu.row(j) = qp.D[idx(k)].row(r.index);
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
        s.derived_t[idx(j)] = -1;
        s.depth[idx(j)] = 0;
      }
    }
  }
  Stage& last = st_[idx(n)];
  last.P = qp.Q[idx(n)];
  last.p = qp.q[idx(n)];
  add_penalties(qp, n, &last.P, nullptr, nullptr, &last.p, nullptr);
  for (int k = n - 1; k >= 0; --k) {
    Stage& s = st_[idx(k)];
    const Stage& nx1 = st_[idx(k + 1)];
    const Eigen::MatrixXd& A = qp.A[idx(k)];
    const Eigen::MatrixXd& B = qp.B[idx(k)];
    const int nu = dims_.nu[idx(k)];
    const int nx = dims_.nx[idx(k)];
    // Every state row of k+1 through the dynamics.
    int depth = 0;  // deepest row of the stack
    for (int j = 0; j < nx1.state_rows; ++j) {
      depth = std::max(depth, nx1.depth[idx(j)]);
      if (s.stacked >= s.mu.rows()) return false;
      const int r = s.stacked++;
      s.mx.row(r).noalias() = nx1.cs.row(j) * A;
      s.mu.row(r).noalias() = nx1.cs.row(j) * B;
      s.m[r] = nx1.gs[j] - nx1.cs.row(j).dot(qp.b[idx(k)]);
      s.own_index[idx(r)] = -1;
      s.next_index[idx(r)] = j;
    }
    // Q-function.
    // (Products through core::gemm_*: fixed-size kernels for the 6 / 12 shapes.)
    core::gemm_nn(s.PA, nx1.P, A, false);
    core::gemm_nn(s.PB, nx1.P, B, false);
    s.Huu = qp.R[idx(k)];
    core::gemm_tn(s.Huu, B, s.PB, true);
    s.Hux = qp.S[idx(k)];
    core::gemm_tn(s.Hux, B, s.PA, true);
    s.t1 = nx1.p;
    s.t1.noalias() += nx1.P * qp.b[idx(k)];
    s.hu = qp.r[idx(k)];
    s.hu.noalias() += B.transpose() * s.t1;
    add_penalties(qp, k, nullptr, &s.Hux, &s.Huu, nullptr, &s.hu);
    // Fixed inputs u_B = beta leave the Q-function of the free ones (null-space
    // elimination): Huu's rows and columns of B replaced by the identity, Hux's
    // rows of B zeroed, hu_F += Huu_FB beta, the rows' B columns moved to their
    // right-hand sides.  The laws below then give exactly K_B = 0, k_B = 0 (beta
    // is added after).  Eliminating the bounds through the Schur complement of
    // Huu instead fails here: with B rank-deficient (12 rotors, 6 DoF) and P
    // large, Huu = R + B^T P B is so ill-conditioned that K_B = -Huu^-1 Hux +
    // Huu^-1 Hux cancels to noise and P grows without bound along the horizon.
    if (s.nfixed > 0) s.mu0.topRows(s.stacked) = s.mu.topRows(s.stacked);  // forward()'s fixed-input multipliers
    s.L = s.Huu;
    s.Huxm = s.Hux;
    s.hum = s.hu;
    if (s.nfixed > 0) {
      for (int i = 0; i < nu; ++i) {
        if (s.fixed[idx(i)] < 0) continue;
        const double beta = s.fixed_value[i];
        s.hum.noalias() += beta * s.Huu.col(i);
        if (s.stacked > 0) s.m.head(s.stacked).noalias() -= beta * s.mu.col(i).head(s.stacked);
      }
      for (int i = 0; i < nu; ++i) {
        if (s.fixed[idx(i)] < 0) continue;
        s.L.row(i).setZero();
        s.L.col(i).setZero();
        s.L(i, i) = 1.0;
        s.Huxm.row(i).setZero();
        s.hum[i] = 0.0;
        if (s.stacked > 0) s.mu.col(i).head(s.stacked).setZero();
      }
    }
    // A row whose free-input part is negligible next to its state part is a row
    // on x_k alone (rank reduction below): eliminating it with the free inputs
    // would take gains of the size of that ratio.
    for (int j = 0; j < s.stacked; ++j) {
      const double input = s.mu.row(j).lpNorm<Eigen::Infinity>();
      if (input > 0.0 && input <= kWeakInput * std::max(input, s.mx.row(j).lpNorm<Eigen::Infinity>())) s.mu.row(j).setZero();
    }
    if (!cholesky(s.L)) return false;
    const int free_inputs = nu - s.nfixed;
    // Unconstrained laws of the free inputs.
    s.K = -s.Huxm;
    core::cholesky_solve_in_place(s.L, s.K);
    s.kv = -s.hum;
    core::cholesky_solve_in_place(s.L, s.kv);
    // The rows eliminated here: all stacked ones, or the range part of a degenerate stack.
    auto schur = [&](int r) {
      auto W = s.W.leftCols(r);
      W = s.mu.topRows(r).transpose();
      core::cholesky_solve_in_place(s.L, W);
      auto Sc = s.Sc.topLeftCorner(r, r);
      Sc.noalias() = s.mu.topRows(r) * W;
      if (!cholesky(Sc)) return false;
      // A pivot this small next to the largest is a dependent row, not a constraint.
      const auto d = Sc.diagonal().array().abs();
      return d.minCoeff() > kRankThreshold * d.maxCoeff();
    };
    int r = s.stacked;
    if (r > 0 && (r > free_inputs || !schur(r))) {
      // Rank reduction: Q^T applied to [Mu Mx m]; the first rank rows keep an
      // input part, the others are rows on x_k alone.
      s.degenerate = true;
      const Eigen::Index cap = s.aug.rows();
      s.aug.setZero();
      s.aug.topLeftCorner(r, nu) = s.mu.topRows(r);
      s.aug.block(0, nu, r, nx) = s.mx.topRows(r);
      s.aug.col(nu + nx).head(r) = s.m.head(r);
      s.qr.compute(s.aug.leftCols(nu));
      const int rank = static_cast<int>(s.qr.rank());
      apply_qt(s.qr, s.aug, s.ws);
      // The rows without input part may be dependent on x_k: a second QR keeps
      // an independent set (dependent ones must read 0 = 0, else the active
      // set contradicts itself).
      const Eigen::Index rest = cap - rank;
      s.aug2.setZero();
      s.aug2.topRows(rest) = s.aug.bottomRightCorner(rest, nx + 1);
      s.qr2.compute(s.aug2.leftCols(nx));
      const int rank2 = static_cast<int>(s.qr2.rank());
      apply_qt(s.qr2, s.aug2, s.ws2);
      for (Eigen::Index t = rank2; t < cap; ++t)
        if (std::abs(s.aug2(t, nx)) > kDependentRhs * (1.0 + s.aug2.col(nx).lpNorm<Eigen::Infinity>())) return false;
      for (int t = 0; t < rank2; ++t) {
        if (depth + 1 > kMaxDerivations) {
          ++dropped_;
          continue;
        }
        // At k = 0 such a row is a condition on the given x_0 (checked by forward()).
        if (s.state_rows >= s.cs.rows()) return false;
        const int j = s.state_rows++;
        s.cs.row(j) = s.aug2.row(t).head(nx);
        s.gs[j] = s.aug2(t, nx);
        s.state_index[idx(j)] = -1;
        s.derived_t[idx(j)] = t;
        s.depth[idx(j)] = depth + 1;
      }
      s.rank = rank;
      s.mu.topRows(rank) = s.aug.topLeftCorner(rank, nu);
      s.mx.topRows(rank) = s.aug.block(0, nu, rank, nx);
      s.m.head(rank) = s.aug.col(nu + nx).head(rank);
      r = rank;
      if (r > 0 && !schur(r)) return false;
    }
    s.eliminated = r;
    if (r > 0) {
      // nu = Sc^-1 ((Mu K + Mx) x + Mu k - m);  u -= W nu.
      const auto schol = s.Sc.topLeftCorner(r, r).triangularView<Eigen::Lower>();
      const auto W = s.W.leftCols(r);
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
    for (int i = 0; i < nu; ++i)
      if (s.fixed[idx(i)] >= 0) s.kv[i] = s.fixed_value[i];
    // V_k(x) = Q(x, K x + k):  P = Hxx + Hux^T K + K^T (Hux + Huu K),
    // p = hx + Hux^T k + K^T (hu + Huu k), with the blocks as they are (fixed
    // inputs included).
    if (s.P.size() > 0) {
      s.T = s.Hux;
      core::gemm_nn(s.T, s.Huu, s.K, true);
      auto g = gu_.head(nu);
      g = s.hu;
      g.noalias() += s.Huu * s.kv;
      s.P = qp.Q[idx(k)];
      core::gemm_tn(s.P, A, s.PA, true);
      core::gemm_tn(s.P, s.Hux, s.K, true);
      core::gemm_tn(s.P, s.K, s.T, true);
      s.p = qp.q[idx(k)];
      s.p.noalias() += A.transpose() * s.t1;
      s.p.noalias() += s.Hux.transpose() * s.kv;
      s.p.noalias() += s.K.transpose() * g;
      add_penalties(qp, k, &s.P, nullptr, nullptr, &s.p, nullptr);
      core::symmetrize(s.P);
    }
  }
  return true;
}

bool ActiveSetRiccati::forward(const OcpQp& qp, const Eigen::Ref<const Eigen::VectorXd>& x0, OcpQpSolution& sol) {
  const int n = dims_.horizon();
  for (auto& v : nu_) v.setZero();
  sol.x[0] = x0;
  // Rows that reached x_0 (derived at stage 0): conditions the given x_0 must
  // meet for this active set; their multipliers are free (x_0 has no
  // stationarity condition), zero is chosen.
  sweep_ = &sol;
  Stage& first = st_[0];
  bool consistent = true;
  for (int j = 0; j < first.state_rows; ++j) {
    first.srnu[j] = 0.0;
    const double residual = first.cs.row(j).dot(x0) - first.gs[j];
    if (std::abs(residual) > kConditionTolerance * (1.0 + std::abs(first.gs[j]))) consistent = false;
  }
  for (int k = 0; k < n; ++k) {
    const std::size_t s = idx(k);
    Stage& st = st_[s];
    sol.u[s] = st.kv;
    sol.u[s].noalias() += st.K * sol.x[s];
    sol.x[s + 1] = qp.b[s];
    sol.x[s + 1].noalias() += qp.A[s] * sol.x[s];
    sol.x[s + 1].noalias() += qp.B[s] * sol.u[s];
    if (st.stacked > 0) stacked_multipliers(k);
    if (st.nfixed > 0) {
      // A fixed input's multiplier from stationarity: Huu u + Hux x + hu + Mu^T nu = 0.
      Eigen::VectorXd& g = st.gfix;
      g = st.hu;
      g.noalias() += st.Huu * sol.u[s];
      g.noalias() += st.Hux * sol.x[s];
      fixed_multipliers(k, g);
    }
  }
  for (int k = 0; k < n; ++k) {
    const std::size_t s = idx(k);
    const Stage& next = st_[s + 1];
    sol.pi[s] = next.p;
    sol.pi[s].noalias() += next.P * sol.x[s + 1];
    for (int j = 0; j < next.state_rows; ++j) sol.pi[s] += next.srnu[j] * next.cs.row(j).transpose();
  }
  return consistent;
}

void ActiveSetRiccati::add_penalty_gradient(const OcpQp& qp, int k, const Eigen::VectorXd& x,
                                            const Eigen::VectorXd* u, double* gx, double* gu) const {
  const std::size_t s = idx(k);
  const int nu = u != nullptr ? dims_.nu[s] : 0;
  for (int j = 0; j < penalty_count_[s]; ++j) {
    const PenaltyRow& p = penalties_[s][idx(j)];
    switch (p.kind) {
      case RowKind::x:
        if (gx) gx[p.index] += p.hess * x[p.index] + p.grad;
        break;
      case RowKind::u:
        if (gu && nu > 0) gu[p.index] += p.hess * (*u)[p.index] + p.grad;
        break;
      case RowKind::g: {
        double v = qp.C[s].row(p.index).dot(x);
        if (nu > 0) v += qp.D[s].row(p.index).dot(*u);
        const double w = p.hess * v + p.grad;
        if (gx) Eigen::Map<Eigen::VectorXd>(gx, dims_.nx[s]) += w * qp.C[s].row(p.index).transpose();
        if (gu && nu > 0) Eigen::Map<Eigen::VectorXd>(gu, nu) += w * qp.D[s].row(p.index).transpose();
        break;
      }
    }
  }
}

bool ActiveSetRiccati::refine_multipliers(const OcpQp& qp, OcpQpSolution& sol) {
  const int n = dims_.horizon();
  if (dropped_ > 0) return false;
  for (const Stage& s : st_)
    if (s.degenerate) return false;
  // base = the gradient of the Lagrangian in x_{k+1} without -pi_k and the state
  // rows of k+1: then pi_k = base + Cs_{k+1}^T nu_s.
  {
    const std::size_t s = idx(n);
    auto base = base_.head(dims_.nx[s]);
    base.noalias() = qp.Q[s] * sol.x[s];
    base += qp.q[s];
    add_penalty_gradient(qp, n, sol.x[s], nullptr, base_.data(), nullptr);
  }
  for (int k = n - 1; k >= 0; --k) {
    const std::size_t s = idx(k);
    Stage& st = st_[s];
    Stage& next = st_[s + 1];
    const int nu = dims_.nu[s], nx = dims_.nx[s], nx1 = dims_.nx[s + 1];
    // The input gradient without the stacked rows' and fixed inputs' terms.
    auto g0 = g0_.head(nu);
    g0.noalias() = qp.R[s] * sol.u[s];
    g0.noalias() += qp.S[s] * sol.x[s];
    g0 += qp.r[s];
    g0.noalias() += qp.B[s].transpose() * base_.head(nx1);
    add_penalty_gradient(qp, k, sol.x[s], &sol.u[s], nullptr, g0_.data());
    // Stacked rows: Mu^T nu = -g0 on the free inputs, nu = -Sc^-1 W^T g0.
    st.nut.setZero();
    const int r = st.eliminated;
    if (r > 0) {
      auto t = t0_.head(r);
      t.noalias() = st.W.leftCols(r).transpose() * g0;
      const auto schol = st.Sc.topLeftCorner(r, r).triangularView<Eigen::Lower>();
      schol.solveInPlace(t);
      schol.adjoint().solveInPlace(t);
      st.nut.head(r) = -t;
    }
    // Not rank-reduced: every state row of k+1 is one of the stacked rows.
    scatter_stacked(k);
    if (st.nfixed > 0) fixed_multipliers(k, g0);  // a fixed input's: the rest of its stationarity
    // pi_k, then the base of stage k: Q x + S^T u + q + A^T pi_k + C^T nu (own rows with an input part).
    sol.pi[s] = base_.head(nx1);
    for (int j = 0; j < next.state_rows; ++j) sol.pi[s] += next.srnu[j] * next.cs.row(j).transpose();
    if (k > 0) {
      auto base = base_.head(nx);
      base.noalias() = qp.Q[s] * sol.x[s];
      base.noalias() += qp.S[s].transpose() * sol.u[s];
      base += qp.q[s];
      base.noalias() += qp.A[s].transpose() * sol.pi[s];
      for (int j = 0; j < st.stacked; ++j) {
        const int own = st.own_index[idx(j)];
        if (own >= 0) base += st.nut[j] * qp.C[s].row(rows_[s][idx(own)].index).transpose();
      }
      add_penalty_gradient(qp, k, sol.x[s], &sol.u[s], base_.data(), nullptr);
    }
  }
  return true;
}

void ActiveSetRiccati::stacked_multipliers(int k) {
  const std::size_t s = idx(k);
  Stage& st = st_[s];
  const OcpQpSolution& sol = *sweep_;
  // Multipliers of the stacked rows: the eliminated ones from the law, the
  // derived ones (rank reduction) from stage k-1, mapped back through Q.
  Eigen::VectorXd& nut = st.nut;
  nut.setZero();
  for (int j = 0; j < st.eliminated; ++j) nut[j] = st.Nx.row(j).dot(sol.x[s]) + st.nv[j];
  if (st.degenerate) {
    // [nu_eliminated; Q2 [nu_derived; 0]] in the basis of the first QR, then Q.
    Eigen::VectorXd& nut2 = st.nut2;
    nut2.setZero();
    for (int j = 0; j < st.state_rows; ++j)
      if (st.derived_t[idx(j)] >= 0) nut2[st.derived_t[idx(j)]] = st.srnu[j];
    apply_q(st.qr2, nut2);
    const Eigen::Index rest = nut.size() - st.rank;
    nut.tail(rest) = nut2.head(rest);
    apply_q(st.qr, nut);
  }
  scatter_stacked(k);
}

void ActiveSetRiccati::scatter_stacked(int k) {
  const std::size_t s = idx(k);
  const Stage& st = st_[s];
  Stage& next = st_[s + 1];
  for (int j = 0; j < st.stacked; ++j) {
    const double v = st.nut[j];
    if (st.own_index[idx(j)] >= 0) nu_[s][st.own_index[idx(j)]] = v;
    const int sr = st.next_index[idx(j)];
    if (sr >= 0) {
      next.srnu[sr] = v;
      if (next.state_index[idx(sr)] >= 0) nu_[s + 1][next.state_index[idx(sr)]] = v;
    }
  }
}

void ActiveSetRiccati::fixed_multipliers(int k, Eigen::Ref<Eigen::VectorXd> g) {
  const std::size_t s = idx(k);
  const Stage& st = st_[s];
  if (st.stacked > 0) g.noalias() += st.mu0.topRows(st.stacked).transpose() * st.nut.head(st.stacked);
  for (int i = 0; i < dims_.nu[s]; ++i)
    if (st.fixed[idx(i)] >= 0) nu_[s][st.fixed[idx(i)]] = -g[i];
}

}  // namespace ocplab::qp
