// Soft rows in the stage-wise QP (exact-penalty slacks) and the structured
// interior point method: the exact-penalty property, the least violation of an
// infeasible hard QP, and agreement with the same QP written with the slacks as
// explicit variables (extra inputs with bounds >= 0 and general rows), which the
// solver handles through its hard-constraint code.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "backends/qp/condensed_qp.hpp"
#include "backends/qp/ocp_qp.hpp"
#include "backends/qp/qp_json.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "core/validation.hpp"
#include "tests/support/qp_samples.hpp"

namespace ocplab::qp {
namespace {

std::size_t at(int k) { return static_cast<std::size_t>(k); }

/// The rows of stage k that have a finite bound, as indices into [x; u; g] (no x at k = 0).
std::vector<int> bounded_rows(const OcpQp& qp, int k) {
  std::vector<int> rows;
  const std::size_t s = at(k);
  const int nx = qp.dims.nx[s], nu = qp.dims.nu[s];
  const auto bounded = [](double lo, double hi) { return std::isfinite(lo) || std::isfinite(hi); };
  if (k > 0)
    for (int i = 0; i < nx; ++i)
      if (bounded(qp.lbx[s][i], qp.ubx[s][i])) rows.push_back(i);
  for (int i = 0; i < nu; ++i)
    if (bounded(qp.lbu[s][i], qp.ubu[s][i])) rows.push_back(nx + i);
  for (int i = 0; i < qp.dims.ng[s]; ++i)
    if (bounded(qp.lg[s][i], qp.ug[s][i])) rows.push_back(nx + nu + i);
  return rows;
}

/// qp with the given rows of every stage soft (L1 weight l1, L2 weight l2 on both sides).
OcpQp soften(const OcpQp& hard, const std::vector<std::vector<int>>& rows, double l1, double l2) {
  OcpQpDims dims = hard.dims;
  dims.ns.clear();
  for (const auto& r : rows) dims.ns.push_back(static_cast<int>(r.size()));
  OcpQp qp(dims);
  const OcpQpDims keep = qp.dims;
  qp = hard;
  qp.dims = keep;
  qp.idxs = rows;
  qp.zl.resize(rows.size());
  qp.zu.resize(rows.size());
  qp.Zl.resize(rows.size());
  qp.Zu.resize(rows.size());
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto ns = static_cast<Eigen::Index>(rows[k].size());
    qp.zl[k] = qp.zu[k] = Eigen::VectorXd::Constant(ns, l1);
    qp.Zl[k] = qp.Zu[k] = Eigen::VectorXd::Constant(ns, l2);
  }
  EXPECT_EQ(qp.soft_rows_error(), "");
  return qp;
}

QpStats solve(const OcpQp& qp, OcpQpSolution& sol) {
  StructuredIpm ipm;
  ipm.setup(qp.dims);
  sol.resize(qp.dims);
  return ipm.solve(qp, sol);
}

double max_multiplier(const OcpQpSolution& sol) {
  double m = 0.0;
  for (const auto* list : {&sol.lam_lbx, &sol.lam_ubx, &sol.lam_lbu, &sol.lam_ubu, &sol.lam_lg, &sol.lam_ug})
    for (const Eigen::VectorXd& v : *list)
      if (v.size() > 0) m = std::max(m, v.maxCoeff());
  return m;
}

double max_slack(const OcpQpSolution& sol) {
  double m = 0.0;
  for (const auto* list : {&sol.sl, &sol.su})
    for (const Eigen::VectorXd& v : *list)
      if (v.size() > 0) m = std::max(m, v.maxCoeff());
  return m;
}

TEST(SoftQp, AboveTheMultipliersTheSoftQpIsTheHardQp) {
  const OcpQpDims dims = OcpQpDims::uniform(12, 5, 3, 2, 1);
  for (unsigned seed : {1u, 2u, 3u}) {
    const OcpQp hard = testing::random_feasible_qp(dims, seed);
    OcpQpSolution hs;
    ASSERT_EQ(solve(hard, hs).status, core::StatusCode::success) << seed;
    const double lam = max_multiplier(hs);
    ASSERT_GT(lam, 1e-3) << "the sample must have active rows";
    std::vector<std::vector<int>> rows;
    for (int k = 0; k <= dims.horizon(); ++k) rows.push_back(bounded_rows(hard, k));
    const OcpQp soft = soften(hard, rows, 2.0 * lam + 1.0, 0.0);
    OcpQpSolution ss;
    const QpStats st = solve(soft, ss);
    ASSERT_EQ(st.status, core::StatusCode::success) << seed << ": " << st.message;
    EXPECT_LE(kkt_residuals(soft, ss).max(), 1e-7) << seed;
    EXPECT_LE(max_slack(ss), 1e-7) << seed;
    for (int k = 0; k <= dims.horizon(); ++k) {
      EXPECT_LE((ss.x[at(k)] - hs.x[at(k)]).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
      EXPECT_LE((ss.u[at(k)] - hs.u[at(k)]).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
    }
    EXPECT_NEAR(objective(soft, ss), objective(hard, hs), 1e-6 * (1.0 + std::abs(objective(hard, hs))));
    // Below the multipliers the penalty is not exact: some row gives way.
    const OcpQp cheap = soften(hard, rows, 0.01 * lam, 0.0);
    OcpQpSolution cs;
    ASSERT_EQ(solve(cheap, cs).status, core::StatusCode::success) << seed;
    EXPECT_GT(max_slack(cs), 1e-4) << seed;
    EXPECT_LT(objective(cheap, cs), objective(hard, hs)) << seed;
  }
}

TEST(SoftQp, AHighPriceOnALooseRowCostsNoExtraIterations) {
  // The controller's defaults (l1 1000, l2 100) on an obstacle-like row far from
  // active (the dumped NMPC QP that hit the iteration limit): the slack's multiplier
  // must reach the price at once, not climb to it from 1.
  OcpQpDims dims = OcpQpDims::uniform(20, 2, 1, 1, 0);
  OcpQp qp(dims);
  qp.x0 << 1.0, 0.0;
  for (int k = 0; k <= 20; ++k) {
    const std::size_t s = at(k);
    if (k < 20) {
      qp.A[s] << 1.0, 0.1, 0.0, 1.0;
      qp.B[s] << 0.005, 0.1;
      qp.R[s](0, 0) = 1.0;
      qp.lbu[s][0] = -1.0;
      qp.ubu[s][0] = 1.0;
    }
    qp.Q[s] = Eigen::Matrix2d::Identity();
    if (k > 0) {
      qp.C[s](0, 0) = 1.0;
      qp.ug[s][0] = 14.0;  // x_0 never gets near it
    }
  }
  std::vector<std::vector<int>> rows(21);
  for (int k = 1; k <= 20; ++k) rows[at(k)] = {2 + (k < 20 ? 1 : 0)};
  OcpQpSolution hs, ss;
  const QpStats h = solve(qp, hs);
  ASSERT_EQ(h.status, core::StatusCode::success);
  const QpStats st = solve(soften(qp, rows, 1000.0, 100.0), ss);
  ASSERT_EQ(st.status, core::StatusCode::success) << st.message << " after " << st.iterations;
  EXPECT_LE(st.iterations, h.iterations + 3) << st.iterations << " against " << h.iterations;
  EXPECT_NEAR(st.objective, h.objective, 1e-8 * (1.0 + std::abs(h.objective)));
  EXPECT_LE(max_slack(ss), 1e-9);
}

/// x_{k+1} = x_k + u_k from x_0 = 0, |u| <= 1, cost 1/2 u^2 + 1/2 w x^2: the state
/// cannot reach x_N >= 3 in N = 2 steps (at most 2).
OcpQp unreachable(double l1, double l2) {
  OcpQp qp(OcpQpDims::uniform(2, 1, 1));
  for (int k = 0; k < 2; ++k) {
    qp.A[at(k)](0, 0) = 1.0;
    qp.B[at(k)](0, 0) = 1.0;
    qp.R[at(k)](0, 0) = 1.0;
    qp.lbu[at(k)][0] = -1.0;
    qp.ubu[at(k)][0] = 1.0;
  }
  qp.Q[2](0, 0) = 1e-3;
  qp.lbx[2][0] = 3.0;
  return soften(qp, {{}, {}, {0}}, l1, l2);
}

TEST(SoftQp, AnInfeasibleHardQpReturnsTheLeastViolation) {
  {
    OcpQp hard = unreachable(0.0, 0.0);
    hard.dims.ns.clear();
    for (auto* v : {&hard.zl, &hard.zu, &hard.Zl, &hard.Zu}) v->assign(3, Eigen::VectorXd());
    hard.idxs.assign(3, {});
    OcpQpSolution hs;
    EXPECT_NE(solve(hard, hs).status, core::StatusCode::success);
  }
  // L1: both inputs at their bound, x_2 = 2, the slack takes the remaining 1.
  OcpQpSolution sol;
  const OcpQp l1 = unreachable(100.0, 0.0);
  ASSERT_EQ(solve(l1, sol).status, core::StatusCode::success);
  EXPECT_NEAR(sol.u[0][0], 1.0, 1e-7);
  EXPECT_NEAR(sol.u[1][0], 1.0, 1e-7);
  EXPECT_NEAR(sol.x[2][0], 2.0, 1e-7);
  EXPECT_NEAR(sol.sl[2][0], 1.0, 1e-7);
  EXPECT_NEAR(sol.su[2][0], 0.0, 1e-9);  // no upper bound: no upper slack
  EXPECT_LE(kkt_residuals(l1, sol).max(), 1e-7);
  // The bound's multiplier is the price of its slack: zl + Zl sl - lam_sl with sl > 0, lam_sl = 0.
  EXPECT_NEAR(sol.lam_lbx[2][0], 100.0, 1e-6);
  // L2 only, weight 2: min u0^2/2 + u1^2/2 + 1e-3/2 x^2 + sl^2 with u = 1 still optimal.
  const OcpQp l2 = unreachable(0.0, 2.0);
  ASSERT_EQ(solve(l2, sol).status, core::StatusCode::success);
  EXPECT_NEAR(sol.x[2][0], 2.0, 1e-7);
  EXPECT_NEAR(sol.sl[2][0], 1.0, 1e-7);
  EXPECT_NEAR(sol.lam_lbx[2][0], 2.0, 1e-6);
}

/// The soft QP written out: every soft row of stages 0..N-1 gets two extra inputs
/// (sl, su >= 0, priced by R and r) and becomes two one-sided general rows.
OcpQp explicit_slacks(const OcpQp& soft) {
  const int n = soft.horizon();
  OcpQpDims dims = soft.dims;
  dims.ns.clear();
  for (int k = 0; k <= n; ++k) {
    const int ns = soft.dims.soft(k);
    EXPECT_TRUE(k < n || ns == 0);
    dims.nu[at(k)] += 2 * ns;
    dims.ng[at(k)] += 2 * ns;
  }
  OcpQp qp(dims);
  qp.x0 = soft.x0;
  for (int k = 0; k <= n; ++k) {
    const std::size_t s = at(k);
    const int nx = soft.dims.nx[s], nu = soft.dims.nu[s], ng = soft.dims.ng[s], ns = soft.dims.soft(k);
    if (k < n) {
      qp.A[s] = soft.A[s];
      qp.B[s].leftCols(nu) = soft.B[s];
      qp.b[s] = soft.b[s];
    }
    qp.Q[s] = soft.Q[s];
    qp.q[s] = soft.q[s];
    qp.S[s].topRows(nu) = soft.S[s];
    qp.R[s].topLeftCorner(nu, nu) = soft.R[s];
    qp.r[s].head(nu) = soft.r[s];
    qp.lbx[s] = soft.lbx[s];
    qp.ubx[s] = soft.ubx[s];
    qp.lbu[s].head(nu) = soft.lbu[s];
    qp.ubu[s].head(nu) = soft.ubu[s];
    qp.C[s].topRows(ng) = soft.C[s];
    qp.D[s].topLeftCorner(ng, nu) = soft.D[s];
    qp.lg[s].head(ng) = soft.lg[s];
    qp.ug[s].head(ng) = soft.ug[s];
    for (int j = 0; j < ns; ++j) {
      const int row = soft.idxs[s][at(j)];
      const auto e = static_cast<Eigen::Index>(j);
      const int cl = nu + 2 * j, cu = cl + 1, gl = ng + 2 * j, gu = gl + 1;
      qp.R[s](cl, cl) = soft.Zl[s][e];
      qp.R[s](cu, cu) = soft.Zu[s][e];
      qp.r[s][cl] = soft.zl[s][e];
      qp.r[s][cu] = soft.zu[s][e];
      qp.lbu[s][cl] = qp.lbu[s][cu] = 0.0;
      // The row's value v as a row of [C D] ...
      Eigen::RowVectorXd cx = Eigen::RowVectorXd::Zero(nx), du = Eigen::RowVectorXd::Zero(nu);
      double lo = 0.0, hi = 0.0;
      if (row < nx) {
        cx[row] = 1.0;
        lo = soft.lbx[s][row], hi = soft.ubx[s][row];
        qp.lbx[s][row] = -kInf, qp.ubx[s][row] = kInf;
      } else if (row < nx + nu) {
        du[row - nx] = 1.0;
        lo = soft.lbu[s][row - nx], hi = soft.ubu[s][row - nx];
        qp.lbu[s][row - nx] = -kInf, qp.ubu[s][row - nx] = kInf;
      } else {
        cx = soft.C[s].row(row - nx - nu);
        du = soft.D[s].row(row - nx - nu);
        lo = soft.lg[s][row - nx - nu], hi = soft.ug[s][row - nx - nu];
        qp.lg[s][row - nx - nu] = -kInf, qp.ug[s][row - nx - nu] = kInf;
      }
      // ... v + sl >= lo and v - su <= hi.
      qp.C[s].row(gl) = cx;
      qp.C[s].row(gu) = cx;
      qp.D[s].row(gl).head(nu) = du;
      qp.D[s].row(gu).head(nu) = du;
      qp.D[s](gl, cl) = 1.0;
      qp.D[s](gu, cu) = -1.0;
      qp.lg[s][gl] = lo;
      qp.ug[s][gu] = hi;
      // A side without bound: its slack is pinned to 0 as in the soft QP.
      if (!std::isfinite(lo)) qp.ubu[s][cl] = 1e6, qp.R[s](cl, cl) += 1.0;
      if (!std::isfinite(hi)) qp.ubu[s][cu] = 1e6, qp.R[s](cu, cu) += 1.0;
    }
  }
  return qp;
}

TEST(SoftQp, AgreesWithTheSlacksWrittenAsVariables) {
  // Bounds made tight (half their margin) so that the soft rows are violated and some give way.
  const OcpQpDims dims = OcpQpDims::uniform(10, 4, 2, 2, 2);
  for (unsigned seed : {4u, 5u}) {
    OcpQp hard = testing::random_feasible_qp(dims, seed);
    std::vector<std::vector<int>> rows;
    for (int k = 0; k <= dims.horizon(); ++k) {
      std::vector<int> r = k < dims.horizon() ? bounded_rows(hard, k) : std::vector<int>{};
      // Every other bounded row soft, the rest stays hard.
      std::vector<int> keep;
      for (std::size_t i = 0; i < r.size(); i += 2) keep.push_back(r[i]);
      rows.push_back(keep);
    }
    const OcpQp soft = soften(hard, rows, 0.5, 0.3);
    OcpQpSolution ss, es;
    const QpStats st = solve(soft, ss);
    ASSERT_EQ(st.status, core::StatusCode::success) << seed << ": " << st.message;
    EXPECT_LE(kkt_residuals(soft, ss).max(), 1e-7) << seed;
    EXPECT_GT(max_slack(ss), 1e-3) << seed << ": the weights are low enough for rows to give way";
    const OcpQp ex = explicit_slacks(soft);
    ASSERT_EQ(solve(ex, es).status, core::StatusCode::success) << seed;
    for (int k = 0; k <= dims.horizon(); ++k) {
      EXPECT_LE((ss.x[at(k)] - es.x[at(k)]).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
      const int nu = dims.nu[at(k)];
      EXPECT_LE((ss.u[at(k)] - es.u[at(k)].head(nu)).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
      for (int j = 0; j < soft.dims.soft(k); ++j) {
        EXPECT_NEAR(ss.sl[at(k)][j], es.u[at(k)][nu + 2 * j], 1e-6) << seed << " k " << k << " row " << j;
        EXPECT_NEAR(ss.su[at(k)][j], es.u[at(k)][nu + 2 * j + 1], 1e-6) << seed << " k " << k << " row " << j;
      }
    }
  }
}

TEST(SoftQp, CondensedAndStructuredAgreeOnSoftQps) {
  // Soft input bounds, state bounds (terminal stage too) and general rows, some of them violated.
  const OcpQpDims dims = OcpQpDims::uniform(8, 4, 2, 2, 1);
  for (unsigned seed : {6u, 7u}) {
    const OcpQp hard = testing::random_feasible_qp(dims, seed);
    std::vector<std::vector<int>> rows;
    for (int k = 0; k <= dims.horizon(); ++k) {
      const std::vector<int> r = bounded_rows(hard, k);
      std::vector<int> keep;
      for (std::size_t i = 0; i < r.size(); i += 2) keep.push_back(r[i]);
      rows.push_back(keep);
    }
    const OcpQp soft = soften(hard, rows, 0.4, 0.2);
    OcpQpSolution ss, cs;
    ASSERT_EQ(solve(soft, ss).status, core::StatusCode::success) << seed;
    EXPECT_GT(max_slack(ss), 1e-3) << seed;
    CondensedQp condensed;
    condensed.setup(soft.dims);
    cs.resize(soft.dims);
    const QpStats st = condensed.solve(soft, cs);
    ASSERT_EQ(st.status, core::StatusCode::success) << seed << ": " << st.message;
    // The condensed tolerance holds on the dense QP (see condensed_qp.hpp): 1e-6 here.
    EXPECT_LE(st.kkt.max(), 1e-6) << seed;
    EXPECT_NEAR(st.objective, objective(soft, ss), 1e-7 * (1.0 + std::abs(st.objective))) << seed;
    for (int k = 0; k <= dims.horizon(); ++k) {
      EXPECT_LE((cs.x[at(k)] - ss.x[at(k)]).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
      EXPECT_LE((cs.sl[at(k)] - ss.sl[at(k)]).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
      EXPECT_LE((cs.su[at(k)] - ss.su[at(k)]).lpNorm<Eigen::Infinity>(), 1e-6) << seed << " k " << k;
    }
  }
}

TEST(SoftQp, JsonRoundTripKeepsTheSoftRows) {
  const OcpQp soft = unreachable(100.0, 0.5);
  std::ostringstream out;
  write_qp_json(soft, out);
  const OcpQp back = read_qp_json_string(out.str(), "soft.json");
  EXPECT_EQ(back.dims.ns, (std::vector<int>{0, 0, 1}));
  EXPECT_EQ(back.idxs[2], std::vector<int>{0});
  EXPECT_EQ(back.zl[2][0], 100.0);
  EXPECT_EQ(back.Zu[2][0], 0.5);
  OcpQpSolution a, b;
  ASSERT_EQ(solve(soft, a).status, core::StatusCode::success);
  ASSERT_EQ(solve(back, b).status, core::StatusCode::success);
  EXPECT_EQ(a.sl[2][0], b.sl[2][0]);
  EXPECT_EQ(objective(soft, a), objective(back, b));
  // A QP without soft rows is written without the keys, and reads back without them.
  OcpQp hard(OcpQpDims::uniform(2, 1, 1));
  std::ostringstream plain;
  write_qp_json(hard, plain);
  EXPECT_EQ(plain.str().find("idxs"), std::string::npos);
  EXPECT_TRUE(read_qp_json_string(plain.str(), "hard.json").dims.ns.empty());
  // Bad soft entries are named.
  const auto error_of = [&](const std::string& from, const std::string& to) {
    std::string text = out.str();
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    text.replace(at, from.size(), to);
    try {
      (void)read_qp_json_string(text, "bad.json");
    } catch (const core::ValidationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_EQ(error_of("\"zl\":[100.0]", "\"zl\":[-1]"), "stages[2].zl: weights must be >= 0");
  EXPECT_EQ(error_of("\"idxs\":[0]", "\"idxs\":[5]"), "stages[2].idxs[0]: row 5 out of range [0, 1)");
  EXPECT_EQ(error_of("\"ns\":1", "\"ns\":2"), "stages[2].ns: must be <= nx + nu + ng = 1 (got 2)");
}

TEST(SoftQp, BadSoftRowsAreNamed) {
  OcpQp qp = unreachable(1.0, 0.0);
  qp.idxs[2][0] = 7;
  EXPECT_EQ(qp.soft_rows_error(), "idxs[2][0]: row 7 out of range (stage has 1 rows)");
  qp.idxs[2][0] = 0;
  qp.zl[2][0] = -1.0;
  EXPECT_EQ(qp.soft_rows_error(), "zl[2][0]: must be finite and >= 0 (got -1)");
  OcpQpSolution sol;
  EXPECT_EQ(solve(qp, sol).status, core::StatusCode::invalid_input);
  OcpQp first = unreachable(1.0, 0.0);
  OcpQpDims d = first.dims;
  d.ns = {1, 0, 1};
  OcpQp z(d);
  z.idxs[0] = {0};  // stage 0's row 0 is x_0, which is given
  z.idxs[2] = {0};
  EXPECT_EQ(z.soft_rows_error(), "idxs[0][0]: stage 0 has no state bounds (x_0 is given)");
}

}  // namespace
}  // namespace ocplab::qp
