// Full condensing against the stage-wise QP it eliminates and against the
// structured interior point solver, on random feasible QPs with active bounds.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "backends/qp/condensed_qp.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "core/validation.hpp"
#include "tests/support/allocation_counter.hpp"
#include "tests/support/qp_samples.hpp"

namespace ocplab::qp {
namespace {

using core::StatusCode;

std::size_t at(int k) { return static_cast<std::size_t>(k); }

struct Case {
  int n, nx, nu, ng;
  unsigned seed;
};

// N = 5..20, nx = 4..12, nu = 2..6, ng = 0..3.
const std::vector<Case> kCases = {
    {5, 4, 2, 0, 1}, {8, 6, 3, 1, 2}, {12, 8, 4, 2, 3}, {20, 12, 6, 3, 4},
    {15, 10, 2, 3, 5}, {20, 4, 6, 0, 6}, {10, 12, 3, 2, 7}, {6, 5, 5, 1, 8},
};

OcpQpDims dims_of(const Case& c) { return OcpQpDims::uniform(c.n, c.nx, c.nu, c.ng, c.ng > 0 ? 1 : 0); }

std::string describe(const QpStats& st) {
  std::ostringstream os;
  os << st.message << " after " << st.iterations << " iterations; kkt: stationarity " << st.kkt.stationarity
     << ", equality " << st.kkt.equality << ", inequality " << st.kkt.inequality << ", complementarity "
     << st.kkt.complementarity;
  return os.str();
}

int active_constraints(const OcpQp& qp, const OcpQpSolution& sol) {
  int active = 0;
  for (int k = 0; k <= qp.horizon(); ++k) {
    const std::size_t s = at(k);
    for (const auto* lam : {&sol.lam_lbu[s], &sol.lam_ubu[s], &sol.lam_lg[s], &sol.lam_ug[s]})
      active += static_cast<int>((lam->array() > 1e-6).count());
    if (k > 0) {
      for (const auto* lam : {&sol.lam_lbx[s], &sol.lam_ubx[s]}) active += static_cast<int>((lam->array() > 1e-6).count());
    }
  }
  return active;
}

double primal_difference(const OcpQpSolution& a, const OcpQpSolution& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.x.size(); ++k) {
    d = std::max(d, (a.x[k] - b.x[k]).lpNorm<Eigen::Infinity>());
    if (a.u[k].size() > 0) d = std::max(d, (a.u[k] - b.u[k]).lpNorm<Eigen::Infinity>());
  }
  return d;
}

TEST(RandomQpSamples, AreDeterministicAndSized) {
  const OcpQpDims dims = OcpQpDims::uniform(6, 5, 3, 2, 1);
  const OcpQp a = testing::random_feasible_qp(dims, 11);
  const OcpQp b = testing::random_feasible_qp(dims, 11);
  const OcpQp c = testing::random_feasible_qp(dims, 12);
  EXPECT_EQ(a.dims, dims);
  EXPECT_TRUE(all_finite(a));
  for (int k = 0; k <= 6; ++k) {
    const std::size_t s = at(k);
    EXPECT_EQ(a.Q[s], b.Q[s]);
    EXPECT_EQ(a.lbu[s], b.lbu[s]);
    EXPECT_EQ(a.C[s], b.C[s]);
    // Full stage Hessian positive definite.
    const int nz = dims.nx[s] + dims.nu[s];
    Eigen::MatrixXd h(nz, nz);
    h << a.Q[s], a.S[s].transpose(), a.S[s], a.R[s];
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(h).eigenvalues().minCoeff(), 0.0);
    EXPECT_TRUE(((a.lbu[s].array() < a.ubu[s].array())).all());
  }
  EXPECT_NE(a.B[0], c.B[0]);
}

TEST(CondensedQp, RejectsNonUniformDimensions) {
  CondensedQp solver;
  OcpQpDims dims = OcpQpDims::uniform(5, 4, 2);
  dims.nx[3] = 5;
  try {
    solver.setup(dims);
    FAIL() << "expected ValidationError";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "qp.dims.nx[3]");
  }
  dims = OcpQpDims::uniform(5, 4, 2);
  dims.nu[2] = 1;
  try {
    solver.setup(dims);
    FAIL() << "expected ValidationError";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "qp.dims.nu[2]");
  }
}

// The dense QP is the stage-wise QP with the states eliminated: for any U its
// objective differs from the original one at the simulated trajectory by the
// same constant, and its rows are the state and general rows.
TEST(CondensedQp, DenseQpIsTheEliminatedQp) {
  const Case c{7, 5, 3, 2, 21};
  const OcpQp qp = testing::random_feasible_qp(dims_of(c), c.seed);
  CondensedQp solver;
  solver.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  (void)solver.solve(qp, sol);
  const OcpQp& dense = solver.dense_qp();
  const int nU = c.n * c.nu;
  ASSERT_EQ(dense.dims.nu[0], nU);
  ASSERT_EQ(dense.dims.nx[0], 0);

  std::mt19937 gen(3);
  std::uniform_real_distribution<double> d(-1.0, 1.0);
  std::vector<double> offsets;
  for (int trial = 0; trial < 3; ++trial) {
    OcpQpSolution z(qp.dims);
    Eigen::VectorXd U(nU);
    for (int i = 0; i < nU; ++i) U[i] = d(gen);
    z.x[0] = qp.x0;
    for (int k = 0; k < c.n; ++k) {
      z.u[at(k)] = U.segment(k * c.nu, c.nu);
      z.x[at(k + 1)] = qp.A[at(k)] * z.x[at(k)] + qp.B[at(k)] * z.u[at(k)] + qp.b[at(k)];
    }
    const double f_dense = 0.5 * U.dot(dense.R[0] * U) + dense.r[0].dot(U);
    offsets.push_back(objective(qp, z) - f_dense);
    // Rows: each used dense row reproduces a state component or general row
    // relative to its bounds.
    const Eigen::VectorXd rows = dense.D[0] * U;
    int r = 0;
    for (int k = 1; k <= c.n; ++k) {
      for (int i = 0; i < c.nx; ++i) {
        if (!std::isfinite(qp.lbx[at(k)][i]) && !std::isfinite(qp.ubx[at(k)][i])) continue;
        const double bound = std::isfinite(qp.lbx[at(k)][i]) ? qp.lbx[at(k)][i] : qp.ubx[at(k)][i];
        const double dense_bound = std::isfinite(qp.lbx[at(k)][i]) ? dense.lg[0][r] : dense.ug[0][r];
        EXPECT_NEAR(z.x[at(k)][i] - bound, rows[r] - dense_bound, 1e-10) << k << " " << i;
        ++r;
      }
    }
    for (int k = 0; k <= c.n; ++k) {
      for (int i = 0; i < qp.dims.ng[at(k)]; ++i) {
        if (!std::isfinite(qp.lg[at(k)][i]) && !std::isfinite(qp.ug[at(k)][i])) continue;
        const double g = qp.C[at(k)].row(i).dot(z.x[at(k)]) + qp.D[at(k)].row(i).dot(z.u[at(k)]);
        const double bound = std::isfinite(qp.lg[at(k)][i]) ? qp.lg[at(k)][i] : qp.ug[at(k)][i];
        const double dense_bound = std::isfinite(qp.lg[at(k)][i]) ? dense.lg[0][r] : dense.ug[0][r];
        EXPECT_NEAR(g - bound, rows[r] - dense_bound, 1e-10) << k << " " << i;
        ++r;
      }
    }
    EXPECT_EQ(r, solver.dense_rows_used());
  }
  EXPECT_NEAR(offsets[0], offsets[1], 1e-9 * (1.0 + std::abs(offsets[0])));
  EXPECT_NEAR(offsets[0], offsets[2], 1e-9 * (1.0 + std::abs(offsets[0])));
  // Hessian symmetric; padding rows are empty and unbounded.
  EXPECT_EQ((dense.R[0] - dense.R[0].transpose()).cwiseAbs().maxCoeff(), 0.0);
  for (Eigen::Index row = solver.dense_rows_used(); row < dense.D[0].rows(); ++row) {
    EXPECT_EQ(dense.D[0].row(row).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(dense.lg[0][row], -kInf);
    EXPECT_EQ(dense.ug[0][row], kInf);
  }
}

TEST(CondensedQp, SolvesRandomQpsWithActiveConstraintsLikeTheStructuredSolver) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(::testing::Message() << "N=" << c.n << " nx=" << c.nx << " nu=" << c.nu << " ng=" << c.ng
                                      << " seed=" << c.seed);
    const OcpQp qp = testing::random_feasible_qp(dims_of(c), c.seed);
    CondensedQp condensed;
    condensed.setup(qp.dims);
    OcpQpSolution sol(qp.dims);
    const QpStats st = condensed.solve(qp, sol);
    EXPECT_EQ(st.status, StatusCode::success) << describe(st);
    EXPECT_LE(st.kkt.max(), 1e-8) << describe(st);
    EXPECT_NEAR(st.objective, objective(qp, sol), 1e-12 * std::max(1.0, std::abs(st.objective)));
    EXPECT_GT(active_constraints(qp, sol), 0);

    StructuredIpm structured;
    structured.setup(qp.dims);
    OcpQpSolution ref(qp.dims);
    const QpStats sr = structured.solve(qp, ref);
    EXPECT_EQ(sr.status, StatusCode::success) << "structured: " << describe(sr);
    EXPECT_NEAR(st.objective, sr.objective, 1e-8 * std::max(1.0, std::abs(sr.objective)));
    EXPECT_LE(primal_difference(sol, ref), 1e-6);
  }
}

// The expansion is exact: the stage-wise residuals of the expanded solution are
// the dense QP's residuals at the inner solution (the stationarity in u is the
// dense stationarity, the one in x holds by construction of pi).
TEST(CondensedQp, ExpandedSolutionHasTheDenseResiduals) {
  for (const Case& c : kCases) {
    SCOPED_TRACE(::testing::Message() << "N=" << c.n << " nx=" << c.nx << " nu=" << c.nu << " ng=" << c.ng);
    const OcpQp qp = testing::random_feasible_qp(dims_of(c), c.seed);
    CondensedQp condensed;
    condensed.setup(qp.dims);
    OcpQpSolution sol(qp.dims);
    const QpStats st = condensed.solve(qp, sol);
    ASSERT_EQ(st.status, StatusCode::success) << describe(st);
    const OcpQp& dense = condensed.dense_qp();
    const OcpQpSolution& dsol = condensed.dense_solution();
    // The dense stationarity residual, by hand (kkt_residuals is limited to
    // stages of 256 rows).
    const Eigen::VectorXd grad = dense.R[0] * dsol.u[0] + dense.r[0] - dsol.lam_lbu[0] + dsol.lam_ubu[0] +
                                 dense.D[0].transpose() * (dsol.lam_ug[0] - dsol.lam_lg[0]);
    const double dense_stat = grad.lpNorm<Eigen::Infinity>();
    EXPECT_NEAR(st.kkt.stationarity, dense_stat, 1e-11 + 1e-3 * dense_stat);
    EXPECT_LE(st.kkt.equality, 1e-12);
    EXPECT_LE(st.kkt.inequality, 1e-9);
    EXPECT_LE(st.kkt.max(), 1e-8) << describe(st);
    // The structured solver at the same tolerance: same solution.
    StructuredIpm structured;
    structured.setup(qp.dims);
    OcpQpSolution ref(qp.dims);
    ASSERT_EQ(structured.solve(qp, ref).status, StatusCode::success);
    EXPECT_LE(primal_difference(sol, ref), 1e-6);
    for (int k = 0; k < c.n; ++k)
      EXPECT_LE((sol.pi[at(k)] - ref.pi[at(k)]).lpNorm<Eigen::Infinity>(), 1e-5) << k;
  }
}

TEST(CondensedQp, OneSidedBounds) {
  testing::RandomQpOptions opt;
  opt.two_sided = false;
  opt.bound_fraction = 0.8;
  for (unsigned seed = 30; seed < 36; ++seed) {
    SCOPED_TRACE(seed);
    const OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(10, 6, 4, 2, 1), seed, opt);
    CondensedQp condensed;
    condensed.setup(qp.dims);
    OcpQpSolution sol(qp.dims);
    const QpStats st = condensed.solve(qp, sol);
    ASSERT_EQ(st.status, StatusCode::success) << describe(st);
    EXPECT_LE(st.kkt.max(), 1e-8) << describe(st);
    EXPECT_GT(active_constraints(qp, sol), 0);
    StructuredIpm structured;
    structured.setup(qp.dims);
    OcpQpSolution ref(qp.dims);
    ASSERT_EQ(structured.solve(qp, ref).status, StatusCode::success);
    EXPECT_LE(primal_difference(sol, ref), 1e-6);
  }
}

// General rows with lg == ug: both solvers reject them with a clear status
// (a barrier has no interior there) instead of diverging.
TEST(CondensedQp, EqualityRowsAreRejected) {
  testing::RandomQpOptions opt;
  opt.equality_fraction = 0.4;
  const OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(10, 6, 4, 2, 1), 40, opt);
  CondensedQp condensed;
  condensed.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(condensed.solve(qp, sol).status, StatusCode::invalid_input);
  StructuredIpm structured;
  structured.setup(qp.dims);
  EXPECT_EQ(structured.solve(qp, sol).status, StatusCode::invalid_input);
}

TEST(CondensedQp, InactiveConstraintsGiveTheUnconstrainedMinimizer) {
  testing::RandomQpOptions opt;
  opt.active = false;
  const OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(8, 5, 2, 1), 40, opt);
  CondensedQp condensed;
  condensed.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  const QpStats st = condensed.solve(qp, sol);
  ASSERT_EQ(st.status, StatusCode::success) << describe(st);
  EXPECT_LE(st.kkt.max(), 1e-8) << describe(st);
  EXPECT_EQ(active_constraints(qp, sol), 0);
}

TEST(CondensedQp, SolveDoesNotAllocateAfterSetup) {
  OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING();
  const Case c{12, 8, 4, 2, 50};
  const OcpQp qp = testing::random_feasible_qp(dims_of(c), c.seed);
  // A QP of the same dims with other bounds (a different number of dense rows).
  testing::RandomQpOptions opt;
  opt.bound_fraction = 0.3;
  const OcpQp other = testing::random_feasible_qp(dims_of(c), c.seed + 1, opt);
  CondensedQp condensed;
  condensed.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  QpStats st, st_other, st_warm;
  {
    testing::AllocationScope scope;
    st = condensed.solve(qp, sol);
    st_other = condensed.solve(other, sol);
    st_warm = condensed.solve(other, sol, true);
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(st.status, StatusCode::success) << describe(st);
  EXPECT_EQ(st_other.status, StatusCode::success) << describe(st_other);
  EXPECT_EQ(st_warm.status, StatusCode::success) << describe(st_warm);
  EXPECT_LE(st_warm.kkt.max(), 1e-8) << describe(st_warm);
}

TEST(CondensedQp, BoundsChangingBetweenSolvesGiveEachQpsSolution) {
  const OcpQpDims dims = OcpQpDims::uniform(10, 6, 3, 2, 0);
  CondensedQp condensed;
  condensed.setup(dims);
  StructuredIpm structured;
  structured.setup(dims);
  OcpQpSolution sol(dims), ref(dims);
  int previous_rows = -1;
  bool rows_changed = false;
  for (double fraction : {0.9, 0.2, 0.6, 0.0}) {
    testing::RandomQpOptions opt;
    opt.bound_fraction = fraction;
    const OcpQp qp = testing::random_feasible_qp(dims, 60, opt);
    const QpStats st = condensed.solve(qp, sol);
    ASSERT_EQ(st.status, StatusCode::success) << fraction << ": " << describe(st);
    EXPECT_LE(st.kkt.max(), 1e-8) << fraction << ": " << describe(st);
    ASSERT_EQ(structured.solve(qp, ref).status, StatusCode::success);
    EXPECT_LE(primal_difference(sol, ref), 1e-6) << fraction;
    rows_changed = rows_changed || (previous_rows >= 0 && previous_rows != condensed.dense_rows_used());
    previous_rows = condensed.dense_rows_used();
  }
  EXPECT_TRUE(rows_changed);
}

TEST(CondensedQp, StatesUnreachableFromX0AreNeverSuccess) {
  OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(6, 4, 2, 0), 70);
  for (int k = 0; k < 6; ++k) {
    qp.lbu[at(k)].setConstant(-0.01);
    qp.ubu[at(k)].setConstant(0.01);
  }
  qp.lbx[1].setConstant(50.0);
  qp.ubx[1].setConstant(60.0);
  CondensedQp condensed;
  condensed.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  const QpStats st = condensed.solve(qp, sol);
  EXPECT_NE(st.status, StatusCode::success);
  EXPECT_TRUE(st.status == StatusCode::qp_infeasible || st.status == StatusCode::max_iterations)
      << static_cast<int>(st.status) << " " << st.message;
  // The solver recovers on the next feasible QP.
  const OcpQp good = testing::random_feasible_qp(qp.dims, 71);
  EXPECT_EQ(condensed.solve(good, sol).status, StatusCode::success);
}

TEST(CondensedQp, NanInTheDataIsReported) {
  OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(5, 4, 2, 1), 80);
  qp.A[2](1, 3) = std::numeric_limits<double>::quiet_NaN();
  CondensedQp condensed;
  condensed.setup(qp.dims);
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(condensed.solve(qp, sol).status, StatusCode::nan_detected);
  qp = testing::random_feasible_qp(OcpQpDims::uniform(5, 4, 2, 1), 80);
  qp.lbx[3][0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(condensed.solve(qp, sol).status, StatusCode::nan_detected);
}

TEST(CondensedQp, OtherDimensionsThanSetupAreInvalidInput) {
  const OcpQp qp = testing::random_feasible_qp(OcpQpDims::uniform(5, 4, 2), 90);
  CondensedQp condensed;
  OcpQpSolution sol(qp.dims);
  EXPECT_EQ(condensed.solve(qp, sol).status, StatusCode::invalid_input);
  condensed.setup(OcpQpDims::uniform(6, 4, 2));
  EXPECT_EQ(condensed.solve(qp, sol).status, StatusCode::invalid_input);
}

}  // namespace
}  // namespace ocplab::qp
