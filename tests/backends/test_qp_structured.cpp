// The Riccati recursion and the structured interior point method against dense
// KKT solves, on small hand-checkable stage-wise QPs.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "backends/qp/active_set_riccati.hpp"
#include "backends/qp/riccati.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "tests/support/allocation_counter.hpp"

namespace ocplab::qp {
namespace {

/// A random LQ problem with a positive definite stage Hessian.
OcpQp random_lq(int n, int nx, int nu, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  auto rnd = [&](int r, int c) {
    Eigen::MatrixXd m(r, c);
    for (int i = 0; i < r; ++i)
      for (int j = 0; j < c; ++j) m(i, j) = d(gen);
    return m;
  };
  OcpQp qp(OcpQpDims::uniform(n, nx, nu));
  qp.x0 = rnd(nx, 1);
  for (int k = 0; k <= n; ++k) {
    const auto s = static_cast<std::size_t>(k);
    const int nuk = k < n ? nu : 0;
    const Eigen::MatrixXd m = rnd(nx + nuk, nx + nuk);
    const Eigen::MatrixXd h = m * m.transpose() + 0.5 * Eigen::MatrixXd::Identity(nx + nuk, nx + nuk);
    qp.Q[s] = h.topLeftCorner(nx, nx);
    qp.S[s] = h.bottomLeftCorner(nuk, nx);
    qp.R[s] = h.bottomRightCorner(nuk, nuk);
    qp.q[s] = rnd(nx, 1);
    qp.r[s] = rnd(nuk, 1);
    if (k < n) {
      qp.A[s] = Eigen::MatrixXd::Identity(nx, nx) + 0.3 * rnd(nx, nx);
      qp.B[s] = rnd(nx, nu);
      qp.b[s] = 0.1 * rnd(nx, 1);
    }
  }
  return qp;
}

/// random_lq(12, 4, 2, 4) with every input in [-0.2, 0.2] and r times 10, which
/// pushes the unconstrained optimum outside the box (active input bounds).
OcpQp boxed_lq() {
  OcpQp qp = random_lq(12, 4, 2, 4);
  for (int k = 0; k < 12; ++k) {
    qp.lbu[static_cast<std::size_t>(k)].setConstant(-0.2);
    qp.ubu[static_cast<std::size_t>(k)].setConstant(0.2);
    qp.r[static_cast<std::size_t>(k)] *= 10.0;
  }
  return qp;
}

/// Dense solution of the LQ problem with general equality rows (stage, kind, index, value).
Eigen::VectorXd dense_constrained(const OcpQp& qp, const std::vector<std::pair<int, ActiveRow>>& rows,
                                  const std::vector<std::pair<int, PenaltyRow>>& penalties = {}) {
  const int n = qp.horizon(), nx = qp.dims.nx[0], nu = qp.dims.nu[0];
  const int nz = (n + 1) * nx + n * nu;
  const int neq = nx + n * nx + static_cast<int>(rows.size());
  auto xo = [&](int k) { return k * (nx + nu); };
  auto uo = [&](int k) { return k * (nx + nu) + nx; };
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(nz + neq, nz + neq);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(nz + neq);
  for (int k = 0; k <= n; ++k) {
    const auto s = static_cast<std::size_t>(k);
    kkt.block(xo(k), xo(k), nx, nx) = qp.Q[s];
    rhs.segment(xo(k), nx) = -qp.q[s];
    if (k < n) {
      kkt.block(uo(k), uo(k), nu, nu) = qp.R[s];
      kkt.block(uo(k), xo(k), nu, nx) = qp.S[s];
      kkt.block(xo(k), uo(k), nx, nu) = qp.S[s].transpose();
      rhs.segment(uo(k), nu) = -qp.r[s];
    }
  }
  for (const auto& [k, p] : penalties) {
    // hess/2 v^2 + grad v with v = c^T z.
    Eigen::VectorXd c = Eigen::VectorXd::Zero(nz);
    const auto s = static_cast<std::size_t>(k);
    if (p.kind == RowKind::x) c[xo(k) + p.index] = 1.0;
    if (p.kind == RowKind::u) c[uo(k) + p.index] = 1.0;
    if (p.kind == RowKind::g) {
      c.segment(xo(k), nx) = qp.C[s].row(p.index).transpose();
      if (k < n) c.segment(uo(k), nu) = qp.D[s].row(p.index).transpose();
    }
    kkt.topLeftCorner(nz, nz) += p.hess * c * c.transpose();
    rhs.head(nz) -= p.grad * c;
  }
  int row = nz;
  kkt.block(row, xo(0), nx, nx).setIdentity();
  rhs.segment(row, nx) = qp.x0;
  row += nx;
  for (int k = 0; k < n; ++k) {
    const auto s = static_cast<std::size_t>(k);
    kkt.block(row, xo(k), nx, nx) = qp.A[s];
    kkt.block(row, uo(k), nx, nu) = qp.B[s];
    kkt.block(row, xo(k + 1), nx, nx) = -Eigen::MatrixXd::Identity(nx, nx);
    rhs.segment(row, nx) = -qp.b[s];
    row += nx;
  }
  for (const auto& [k, r] : rows) {
    const auto s = static_cast<std::size_t>(k);
    if (r.kind == RowKind::x) kkt(row, xo(k) + r.index) = 1.0;
    if (r.kind == RowKind::u) kkt(row, uo(k) + r.index) = 1.0;
    if (r.kind == RowKind::g) {
      kkt.block(row, xo(k), 1, nx) = qp.C[s].row(r.index);
      if (k < n) kkt.block(row, uo(k), 1, nu) = qp.D[s].row(r.index);
    }
    rhs[row++] = r.value;
  }
  kkt.topRightCorner(nz, neq) = kkt.bottomLeftCorner(neq, nz).transpose();
  return kkt.fullPivLu().solve(rhs);
}

/// Solves qp with the active (and penalty) rows by ActiveSetRiccati and compares
/// primal (to tol), dynamics multipliers and row multipliers (to 10 tol) with the
/// dense KKT solve: after forward(), and again after refine_multipliers() (which
/// must say whether it applies: `refinable`).
void expect_active_set_matches_dense(const OcpQp& qp, const std::vector<std::pair<int, ActiveRow>>& rows, double tol,
                                     bool refinable = true,
                                     const std::vector<std::pair<int, PenaltyRow>>& penalties = {}) {
  const int n = qp.horizon(), nx = qp.dims.nx[0], nu = qp.dims.nu[0];
  ActiveSetRiccati as;
  as.setup(qp.dims);
  for (const auto& [k, r] : rows) ASSERT_TRUE(as.add(k, r));
  for (const auto& [k, p] : penalties) ASSERT_TRUE(as.add_penalty(k, p));
  ASSERT_TRUE(as.factorize(qp));
  OcpQpSolution sol(qp.dims);
  as.forward(qp, qp.x0, sol);
  const Eigen::VectorXd z = dense_constrained(qp, rows, penalties);
  const int nz = (n + 1) * nx + n * nu;
  for (const bool refined : {false, true}) {
    if (refined) {
      const OcpQpSolution before = sol;
      bool refined_ok = false;
      {
        testing::AllocationScope scope;  // the feedback calls it: nothing may allocate
        refined_ok = as.refine_multipliers(qp, sol);
        if (testing::allocation_counting_available()) {
          EXPECT_EQ(scope.count(), 0);
        }
      }
      ASSERT_EQ(refined_ok, refinable);
      if (!refinable) {
        for (int k = 0; k < n; ++k) EXPECT_EQ(sol.pi[static_cast<std::size_t>(k)], before.pi[static_cast<std::size_t>(k)]);
        return;
      }
    }
    for (int k = 0; k <= n; ++k) {
      const auto s = static_cast<std::size_t>(k);
      EXPECT_LT((sol.x[s] - z.segment(k * (nx + nu), nx)).norm(), tol) << k;
      if (k < n) {
        EXPECT_LT((sol.u[s] - z.segment(k * (nx + nu) + nx, nu)).norm(), tol) << k;
        // Dynamics multipliers: the dense system's rows nx + k*nx (sign: pi multiplies A x + B u + b - x+).
        EXPECT_LT((sol.pi[s] - z.segment(nz + nx + k * nx, nx)).norm(), 10 * tol) << k << " refined " << refined;
      }
    }
    std::vector<int> seen(static_cast<std::size_t>(n + 1), 0);
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const int k = rows[i].first;
      EXPECT_NEAR(as.multiplier(k, seen[static_cast<std::size_t>(k)]++), z[nz + nx + n * nx + static_cast<int>(i)],
                  10 * tol)
          << i << " refined " << refined;
    }
  }
}

TEST(ActiveSetRiccati, StateInputAndMixedRowsMatchDenseKkt) {
  const int n = 7, nx = 5, nu = 3;
  OcpQp qp = random_lq(n, nx, nu, 11);
  // Two general rows per stage: one state-only, one mixed.
  qp.dims.ng.assign(n + 1, 2);
  for (int k = 0; k <= n; ++k) {
    const auto s = static_cast<std::size_t>(k);
    qp.C[s] = Eigen::MatrixXd::Random(2, nx);
    qp.D[s] = Eigen::MatrixXd::Zero(2, k < n ? nu : 0);
    if (k < n) qp.D[s].row(1) = Eigen::RowVectorXd::Random(nu);
    qp.lg[s] = Eigen::VectorXd::Constant(2, -kInf);
    qp.ug[s] = Eigen::VectorXd::Constant(2, kInf);
  }
  const std::vector<std::pair<int, ActiveRow>> rows = {
      {1, {RowKind::u, 0, 0.3}},  {2, {RowKind::x, 1, -0.2}}, {3, {RowKind::g, 0, 0.1}},
      {4, {RowKind::g, 1, 0.05}}, {4, {RowKind::u, 2, -0.4}}, {7, {RowKind::x, 0, 0.5}},
      {6, {RowKind::x, 3, 0.0}}};
  expect_active_set_matches_dense(qp, rows, 1e-9);
  // Priced rows (soft sides with a positive slack) on a state, an input and both kinds of general row.
  const std::vector<std::pair<int, PenaltyRow>> priced = {{2, {RowKind::x, 4, 3.0, -0.5}},
                                                          {5, {RowKind::u, 1, 0.0, 0.7}},
                                                          {6, {RowKind::g, 1, 2.0, 0.3}},
                                                          {7, {RowKind::g, 0, 1.5, -0.2}}};
  expect_active_set_matches_dense(qp, rows, 1e-9, true, priced);
}

TEST(ActiveSetRiccati, RowsBeyondTheInputsAreCarriedFurtherBack) {
  const int nx = 5;
  const OcpQp qp = random_lq(7, nx, 3, 12);
  // Four state rows at stage 5 and every input of stage 4 fixed: stage 4 cannot
  // satisfy them, the rank-reduced remainder goes to stages 3, 2, ...
  std::vector<std::pair<int, ActiveRow>> rows = {{5, {RowKind::x, 0, 0.1}},  {5, {RowKind::x, 1, -0.1}},
                                                 {5, {RowKind::x, 2, 0.2}},  {5, {RowKind::x, 3, 0.0}},
                                                 {4, {RowKind::u, 0, 0.05}}, {4, {RowKind::u, 2, -0.05}}};
  expect_active_set_matches_dense(qp, rows, 1e-8, false);  // rank-reduced stages: no refinement
  // x_1 fixed completely with three inputs at stage 0: two conditions on the
  // given x_0, met by the x_0 that reaches x_1 = 0 with some u_0, not by others.
  ActiveSetRiccati over;
  over.setup(qp.dims);
  for (int i = 0; i < nx; ++i) over.add(1, {RowKind::x, i, 0.0});
  ASSERT_TRUE(over.factorize(qp));
  OcpQpSolution sol(qp.dims);
  EXPECT_FALSE(over.forward(qp, qp.x0, sol));
  // x_0 with A x_0 + B u + b = 0 for u = (0.1, -0.2, 0.3): a least-squares solve.
  const Eigen::Vector3d u(0.1, -0.2, 0.3);
  const Eigen::VectorXd fit = qp.A[0].fullPivLu().solve(-(qp.B[0] * u + qp.b[0]));
  ASSERT_TRUE(over.forward(qp, fit, sol));
  EXPECT_LT(sol.x[1].lpNorm<Eigen::Infinity>(), 1e-9);
  EXPECT_LT((sol.u[0] - u).lpNorm<Eigen::Infinity>(), 1e-8);
}

TEST(Riccati, MatchesDenseKktSolve) {
  const OcpQp qp = random_lq(8, 5, 3, 1);
  Riccati ric;
  ric.setup(qp.dims);
  for (int k = 0; k <= 8; ++k) {
    const auto s = static_cast<std::size_t>(k);
    ric.Q[s] = qp.Q[s];
    ric.S[s] = qp.S[s];
    ric.R[s] = qp.R[s];
    ric.q[s] = qp.q[s];
    ric.r[s] = qp.r[s];
    if (k < 8) ric.b[s] = qp.b[s];
  }
  ASSERT_TRUE(ric.factorize(qp));
  ric.backward_vectors(qp);
  OcpQpSolution sol(qp.dims);
  ric.forward(qp, qp.x0, sol.x, sol.u, &sol.pi);
  const Eigen::VectorXd z = dense_constrained(qp, {});
  for (int k = 0; k <= 8; ++k) {
    EXPECT_LT((sol.x[static_cast<std::size_t>(k)] - z.segment(k * 8, 5)).norm(), 1e-9) << k;
    if (k < 8) {
      EXPECT_LT((sol.u[static_cast<std::size_t>(k)] - z.segment(k * 8 + 5, 3)).norm(), 1e-9) << k;
    }
  }
  // The costates are the dynamics multipliers: the KKT conditions hold.
  EXPECT_LT(kkt_residuals(qp, sol).max(), 1e-9);
  Eigen::VectorXd u0(3);
  ric.first_input(qp.x0, u0);
  EXPECT_LT((u0 - sol.u[0]).norm(), 1e-12);
}

TEST(StructuredIpm, UnconstrainedEqualsRiccati) {
  const OcpQp qp = random_lq(10, 6, 3, 3);
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  const QpStats st = ipm.solve(qp, sol);
  ASSERT_EQ(st.status, core::StatusCode::success) << st.message;
  EXPECT_LE(st.iterations, 2);
  EXPECT_LT(st.kkt.max(), 1e-9);
}

TEST(StructuredIpm, BoxBoundedInputsSatisfyKkt) {
  OcpQp qp = boxed_lq();
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  const QpStats st = ipm.solve(qp, sol);
  ASSERT_EQ(st.status, core::StatusCode::success) << st.message;
  EXPECT_LT(st.kkt.max(), 1e-8);
  int active = 0;
  for (int k = 0; k < 12; ++k)
    for (int i = 0; i < 2; ++i) active += std::abs(std::abs(sol.u[static_cast<std::size_t>(k)][i]) - 0.2) < 1e-8;
  EXPECT_GT(active, 0);
  // A second solve of the same QP allocates nothing.
  testing::AllocationScope scope;
  const QpStats again = ipm.solve(qp, sol);
  if (testing::allocation_counting_available()) {
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(again.status, core::StatusCode::success);
}

TEST(StructuredIpm, ConvergesToTheSameSolutionWhateverTheCostsUnits) {
  // Every cost term times 1e6: the same minimizer, multipliers 1e6 larger.  With
  // absolute stationarity and complementarity tolerances this QP hit the iteration
  // limit (residuals of 1e-10 are below the rounding of 1e6 gradients); relative to
  // kkt_scale it converges.  The cold start (mu0 = 0.5) is absolute: 8 more
  // iterations here to reach multipliers of 1e6.
  OcpQp qp = boxed_lq();
  OcpQp big = qp;
  for (int k = 0; k <= 12; ++k) {
    const auto s = static_cast<std::size_t>(k);
    for (Eigen::MatrixXd* m : {&big.Q[s], &big.S[s], &big.R[s]}) *m *= 1e6;
    big.q[s] *= 1e6;
    big.r[s] *= 1e6;
  }
  EXPECT_DOUBLE_EQ(kkt_scale(big), 1e6 * kkt_scale(qp));
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  OcpQpSolution a(qp.dims), b(qp.dims);
  const QpStats sa = ipm.solve(qp, a);
  const QpStats sb = ipm.solve(big, b);
  ASSERT_EQ(sa.status, core::StatusCode::success) << sa.message;
  ASSERT_EQ(sb.status, core::StatusCode::success) << sb.message;
  EXPECT_LE(sb.iterations, sa.iterations + 10);
  for (int k = 0; k < 12; ++k) {
    const auto s = static_cast<std::size_t>(k);
    EXPECT_LT((a.u[s] - b.u[s]).lpNorm<Eigen::Infinity>(), 1e-8) << k;
    EXPECT_LT((1e6 * a.lam_ubu[s] - b.lam_ubu[s]).lpNorm<Eigen::Infinity>(), 1e-6 * 1e6 * (1.0 + a.lam_ubu[s].lpNorm<Eigen::Infinity>())) << k;
  }
}

TEST(StructuredIpm, StopsAtItsDeadline) {
  OcpQp qp = boxed_lq();
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  ipm.set_deadline(QpSolver::Clock::now());  // already passed
  const QpStats late = ipm.solve(qp, sol);
  EXPECT_EQ(late.status, core::StatusCode::timeout);
  EXPECT_EQ(late.iterations, 0);
  EXPECT_TRUE(sol.u[0].allFinite());
  ipm.set_deadline(QpSolver::Clock::now() + std::chrono::seconds(10));
  EXPECT_EQ(ipm.solve(qp, sol).status, core::StatusCode::success);
}

TEST(StructuredIpm, ContradictoryBoundsAreInfeasible) {
  OcpQp qp = random_lq(5, 3, 2, 5);
  for (int k = 0; k < 5; ++k) {
    qp.lbu[static_cast<std::size_t>(k)].setConstant(-0.01);
    qp.ubu[static_cast<std::size_t>(k)].setConstant(0.01);
  }
  // x_1 far from anything reachable in one step.
  qp.lbx[1].setConstant(50.0);
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  const QpStats st = ipm.solve(qp, sol);
  EXPECT_EQ(st.status, core::StatusCode::qp_infeasible) << st.message;
  // The next good QP succeeds again.
  const OcpQp good = random_lq(5, 3, 2, 5);
  EXPECT_EQ(ipm.solve(good, sol).status, core::StatusCode::success);
}

TEST(StructuredIpm, NanDataIsReported) {
  OcpQp qp = random_lq(4, 3, 2, 6);
  qp.Q[2](1, 1) = std::numeric_limits<double>::quiet_NaN();
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(ipm.solve(qp, sol).status, core::StatusCode::nan_detected);
}

}  // namespace
}  // namespace ocplab::qp
