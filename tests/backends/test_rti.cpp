// The real-time iteration SQP on the free-flyer NMPC problem: tangent maps,
// convergence of the iterated SQP to Ipopt's optimum, the fast feedback path
// against the exact QP solution, zero allocations, and failure handling.
#include <gtest/gtest.h>

#include <utility>

#include "backends/ipopt/ipopt_solver.hpp"
#include "backends/qp/condensed_qp.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "backends/rti/rti_sqp.hpp"
#include "backends/solver.hpp"
#include "core/dense_kernels.hpp"
#include "core/manifold.hpp"
#include "integrators/rk4.hpp"
#include "problems/scenario.hpp"
#include "tests/support/allocation_counter.hpp"

namespace ocplab::backends::rti {
namespace {

/// A shipped scenario whose NMPC keeps the plan's hard bounds (state and input): these
/// tests exercise the QP's bound handling, the experiments drop them (docs/experiments.md).
problems::Scenario with_plan_bounds(const std::string& name) {
  problems::Scenario s = problems::load_scenario(problems::resolve_scenario(name));
  s.controller.bounds = s.bounds;
  return s;
}

core::Ocp step_nmpc(int horizon = 20) {
  problems::Scenario s = with_plan_bounds("step");
  s.controller.N = horizon;
  return problems::build_nmpc_ocp(s);
}

TEST(TangentSpace, MatchesManifoldBasisAndInverts) {
  const core::Ocp ocp = step_nmpc();
  const core::TangentSpace t(ocp.model());
  EXPECT_EQ(t.ndx(), 12);
  Eigen::VectorXd x = Eigen::VectorXd::Random(13);
  x.segment<4>(6).normalize();
  const std::vector<int> q = ocp.model().quaternion_offsets();
  const Eigen::MatrixXd e = core::tangent_basis(x, q);
  Eigen::MatrixXd out(13, 12);
  t.right_basis(Eigen::MatrixXd::Identity(13, 13), x, out);
  EXPECT_LT((out - e).norm(), 1e-14);
  Eigen::MatrixXd pinv(12, 13);
  t.left_pseudo_inverse(Eigen::MatrixXd::Identity(13, 13), x, pinv);
  EXPECT_LT((pinv * e - Eigen::MatrixXd::Identity(12, 12)).norm(), 1e-13);
  const Eigen::VectorXd dx = 0.1 * Eigen::VectorXd::Random(12);
  Eigen::VectorXd y(13), back(12);
  t.plus(x, dx, y);
  t.minus(y, x, back);
  EXPECT_LT((back - dx).norm(), 1e-12);
  EXPECT_LT((y - core::state_plus(x, dx, q)).norm(), 1e-14);
}

TEST(RtiSqp, IteratedSqpConvergesToIpoptOptimum) {
  core::Ocp ocp = step_nmpc(20);
  RtiSqp rti(ocp);
  rti.initialize_from_bounds(ocp.initial_state());
  const SqpResult res = rti.solve(ocp.initial_state());
  ASSERT_EQ(res.status, core::StatusCode::success) << res.message;
  SolverConfig cfg;
  cfg.options = {{"tol", "1e-12"}, {"hessian_approximation", "exact"}};
  auto ipopt = make_solver("ipopt", cfg);
  core::Trajectory guess = rti.trajectory();
  const OcpResult ip = ipopt->solve(ocp, guess);
  ASSERT_TRUE(ip.summary.status.ok()) << core::describe(ip.summary.status);
  EXPECT_LT((ip.trajectory.x - rti.states()).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_LT((ip.trajectory.u - rti.inputs()).lpNorm<Eigen::Infinity>(), 1e-6);
  EXPECT_NEAR(ip.summary.cost, res.cost, 1e-6 * (1.0 + std::abs(res.cost)));
}

TEST(RtiSqp, RegisteredAsBackendRti) {
  core::Ocp ocp = step_nmpc(20);
  auto rti = make_solver("rti", {.options = {{"max_iter", "60"}}});
  core::Trajectory guess;
  guess.x = ocp.initial_state().replicate(1, 21);
  guess.u = Eigen::MatrixXd::Zero(6, 20);
  const OcpResult r = rti->solve(ocp, guess);
  ASSERT_EQ(r.summary.status.code, core::StatusCode::success) << core::describe(r.summary.status);
  EXPECT_LT(r.summary.c_max, 1e-8);
  EXPECT_EQ(r.summary.backend, "rti");
  // The planning problem has terminal equalities: unsupported, with the reason.
  problems::Scenario s = with_plan_bounds("step");
  s.knots = 21;
  const core::Ocp plan = problems::build_planning_ocp(s);
  const OcpResult u = rti->solve(plan, problems::initial_guess(s, plan));
  EXPECT_EQ(u.summary.status.code, core::StatusCode::invalid_input);
  EXPECT_NE(u.summary.status.message.find("goal"), std::string::npos) << u.summary.status.message;
  EXPECT_THROW(make_solver("rti", {.options = {{"qp_solver", "dense"}}}), core::ValidationError);
}

/// Runs RTI steps on the model itself (perfect prediction) from the step scenario's start.
struct Loop {
  /// The waypoint step of Fig. 6.4: a set point 1 m along y from the start.
  explicit Loop(int horizon, const std::string& qp_solver = "structured")
      : Loop(step_nmpc(horizon), options(qp_solver)) {}
  /// The same set point for any NMPC (e.g. the formation's).
  Loop(core::Ocp nmpc, const RtiOptions& opt) : ocp(std::move(nmpc)), rti(ocp, opt), x(ocp.initial_state()), u(ocp.nu()) {
    Eigen::VectorXd ref = ocp.initial_state();
    ref[1] += 1.0;
    ocp.set_state_reference(ref);
    rti.initialize_from_bounds(x);
  }
  static RtiOptions options(const std::string& qp_solver) {
    RtiOptions o;
    o.qp_solver = qp_solver;
    return o;
  }
  FeedbackInfo step() {
    rti.prepare();
    const FeedbackInfo info = rti.feedback(x, u);
    integrators::Rk4 rk4(ocp.model());
    Eigen::VectorXd next(ocp.nx());
    rk4.step(x, u, ocp.parameters(), ocp.time_steps()[0], next);
    x = next;
    rti.shift();
    return info;
  }
  core::Ocp ocp;
  RtiSqp rti;
  Eigen::VectorXd x, u;
};

TEST(RtiSqp, ClosedLoopOnTheModelConvergesAndFastFeedbackIsExact) {
  Loop loop(20);
  qp::StructuredIpm ipm;
  ipm.setup(loop.rti.qp().dims);
  qp::OcpQpSolution exact(loop.rti.qp().dims);
  int fast = 0;
  for (int i = 0; i < 300; ++i) {
    const FeedbackInfo info = loop.step();
    ASSERT_EQ(info.status, core::StatusCode::success) << i << ": " << info.message;
    EXPECT_LT(info.kkt, 1e-8 * qp::kkt_scale(loop.rti.qp())) << i;
    if (!info.fast_path) continue;
    // The forward sweep with the predicted active set is the exact QP solution.
    ++fast;
    const qp::QpStats st = ipm.solve(loop.rti.qp(), exact);
    ASSERT_EQ(st.status, core::StatusCode::success);
    for (int k = 0; k < 20; ++k) {
      const auto s = static_cast<std::size_t>(k);
      EXPECT_LT((exact.u[s] - loop.rti.qp_solution().u[s]).lpNorm<Eigen::Infinity>(), 1e-5) << i << " " << k;
    }
    // The active-set solution is the exact minimizer; the interior point one is
    // above it by at most its duality gap (sum of s_i lam_i <= m * 1e-9).
    EXPECT_LE(info.objective, st.objective + 1e-12) << i;
    EXPECT_LE(st.objective - info.objective, 240 * 1e-9) << i;
  }
  const Eigen::VectorXd ref = loop.ocp.state_reference(0);
  EXPECT_LT((loop.x.head<3>() - ref.head<3>()).norm(), 1e-3);
  EXPECT_GT(fast, 200);  // most steps: Riccati sweeps on the predicted active set
}

TEST(RtiSqp, FastPathAcceptanceDoesNotDependOnTheCostUnits) {
  // The same NMPC with every weight times 1e6: the same minimizers, gradients and
  // multipliers 1e6 larger, and so the sweep's rounding residual.  The fast path's
  // KKT check is relative to those (qp::kkt_scale): the same ticks are on it.  With
  // an absolute 1e-8 the scaled problem fell to the interior point method (residuals
  // of 1e-13 x 1e6).
  auto nmpc = [](double scale) {
    problems::Scenario s = with_plan_bounds("step");
    for (double* w : {&s.controller.W_p, &s.controller.W_theta, &s.controller.W_u, &s.controller.W_pN,
                      &s.controller.W_thetaN})
      *w *= scale;
    return problems::build_nmpc_ocp(s);
  };
  Loop unit(nmpc(1.0), {}), scaled(nmpc(1e6), {});
  int fast_unit = 0, fast_scaled = 0;
  double max_kkt_scaled = 0.0;
  for (int i = 0; i < 60; ++i) {
    const FeedbackInfo a = unit.step(), b = scaled.step();
    ASSERT_EQ(a.status, core::StatusCode::success) << i;
    ASSERT_EQ(b.status, core::StatusCode::success) << i;
    fast_unit += a.fast_path;
    fast_scaled += b.fast_path;
    if (b.fast_path) max_kkt_scaled = std::max(max_kkt_scaled, b.kkt);

    EXPECT_LT((unit.u - scaled.u).lpNorm<Eigen::Infinity>(), 1e-6 * (1.0 + unit.u.lpNorm<Eigen::Infinity>())) << i;
  }
  EXPECT_GE(fast_unit, 50);
  EXPECT_EQ(fast_scaled, fast_unit);
  EXPECT_GT(max_kkt_scaled, 1e-8) << "the scaled residuals should exceed an absolute 1e-8 (else this tests nothing)";
}

TEST(RtiSqp, FliesAroundTheObstacleWithoutEnteringItsBarrier) {
  // The one-obstacle experiment's NMPC towards its goal, started 0.3 m off the
  // line through the sphere's center (a set point straight behind a sphere is a
  // saddle for any local method); flown on the model.  The horizon is 4 s: with
  // the thesis's 2 s (N = 20) and its input bounds the vehicle cannot stop within
  // the horizon at 0.4 m/s, the QP becomes infeasible near the barrier (the hard
  // constraint has no slack), and the controller falls back (tested above).
  problems::Scenario s = with_plan_bounds("obstacle");
  s.controller.soft_obstacles.reset();  // the hard barrier, on the scenario's own surface
  s.controller.obstacle_backoff = 0.0;
  s.initial_state[0] = 0.3;
  s.controller.N = 40;
  core::Ocp ocp = problems::build_nmpc_ocp(s);
  RtiSqp rti(ocp);
  Eigen::VectorXd x = ocp.initial_state(), u(ocp.nu()), next(ocp.nx());
  rti.initialize_from_bounds(x);
  integrators::Rk4 rk4(ocp.model());
  double clearance = std::numeric_limits<double>::infinity();
  int fast = 0;
  const int steps = 400;
  for (int i = 0; i < steps; ++i) {
    rti.prepare();
    const FeedbackInfo info = rti.feedback(x, u);
    ASSERT_EQ(info.status, core::StatusCode::success) << i << ": " << info.message;
    EXPECT_LT(info.kkt, 1e-8 * qp::kkt_scale(rti.qp())) << i;
    fast += info.fast_path;
    rk4.step(x, u, ocp.parameters(), ocp.time_steps()[0], next);
    x = next;
    rti.shift();
    clearance = std::min(clearance, ocp.min_obstacle_clearance(x));
  }
  EXPECT_GT(clearance, -1e-3);  // RTI linearizes the barrier: at most a millimetre inside
  EXPECT_GT(x[1], 9.9);         // past the obstacle, at the goal
  EXPECT_GT(fast, steps / 4);  // the barrier's row moves along the horizon every step near the sphere
}

TEST(RtiSqp, QpSolversAgreeOnFreeFlyerQps) {
  // QPs of the waypoint step as the controller meets them, for both configurations.
  for (const char* name : {"step", "formation_transport"}) {
    problems::Scenario s = with_plan_bounds(name);
    core::Ocp ocp = problems::build_nmpc_ocp(s);
    Eigen::VectorXd ref = ocp.initial_state();
    ref[1] += 1.0;
    ocp.set_state_reference(ref);
    RtiSqp rti(ocp);
    rti.initialize_from_bounds(ocp.initial_state());
    Eigen::VectorXd x = ocp.initial_state(), u(ocp.nu()), next(ocp.nx());
    integrators::Rk4 rk4(ocp.model());
    qp::StructuredIpm structured;
    qp::CondensedQp condensed;
    structured.setup(rti.qp().dims);
    condensed.setup(rti.qp().dims);
    qp::OcpQpSolution a(rti.qp().dims), b(rti.qp().dims);
    for (int i = 0; i < 12; ++i) {
      rti.prepare();
      ASSERT_EQ(rti.feedback(x, u).status, core::StatusCode::success) << name << " " << i;
      const qp::QpStats sa = structured.solve(rti.qp(), a);
      const qp::QpStats sb = condensed.solve(rti.qp(), b);
      ASSERT_EQ(sa.status, core::StatusCode::success) << name << " " << i;
      ASSERT_EQ(sb.status, core::StatusCode::success) << name << " " << i;
      EXPECT_LT(sa.kkt.max(), 1e-8) << name << " " << i;
      EXPECT_LT(sb.kkt.max(), 1e-8) << name << " " << i;
      EXPECT_NEAR(sa.objective, sb.objective, 1e-7 * (1.0 + std::abs(sa.objective))) << name << " " << i;
      EXPECT_LT((a.u[0] - b.u[0]).lpNorm<Eigen::Infinity>(), 1e-5) << name << " " << i;
      rk4.step(x, u, ocp.parameters(), ocp.time_steps()[0], next);
      x = next;
      rti.shift();
    }
  }
}

// The formation's degenerate QPs (it starts on its p_x <= 0 bound; its 12 inputs
// saturate while the bound stays active): bench_rti's captured maneuver at N = 60,
// where every feedback was a 19-iteration interior point solve until the fixed
// inputs left the Schur complement and the preparation seeded the active set.
// From the third tick on every feedback must be a sweep, and the exact QP solution.
TEST(RtiSqp, FormationDegenerateQpsStayOnTheFastPath) {
  problems::Scenario s = with_plan_bounds("formation_transport");
  s.controller.soft_obstacles.reset();
  s.controller.obstacle_backoff = 0.0;
  s.controller.N = 60;
  Loop loop(problems::build_nmpc_ocp(s), {});
  const core::Ocp& ocp = loop.ocp;
  qp::StructuredIpm ipm;
  ipm.setup(loop.rti.qp().dims);
  qp::OcpQpSolution reference(loop.rti.qp().dims);
  int saturated = 0;
  for (int i = 0; i < 12; ++i) {
    const FeedbackInfo info = loop.step();
    ASSERT_EQ(info.status, core::StatusCode::success) << i;
    if (i >= 2) {
      EXPECT_TRUE(info.fast_path) << "tick " << i << ": " << info.qp_iterations << " interior point iterations";
      const qp::QpStats st = ipm.solve(loop.rti.qp(), reference);  // the QP of the step just taken
      ASSERT_EQ(st.status, core::StatusCode::success) << i;
      EXPECT_NEAR(info.objective, st.objective, 1e-6 * (1.0 + std::abs(st.objective))) << i;
    }
    for (int j = 0; j < ocp.nu(); ++j)
      saturated += std::abs(loop.u[j] - ocp.input_upper()[j]) < 1e-9 || std::abs(loop.u[j] - ocp.input_lower()[j]) < 1e-9;
  }
  EXPECT_GT(saturated, 12 * ocp.nu() / 2) << "the maneuver should saturate most inputs (a degenerate QP)";
}

TEST(RtiSqp, FixedSizeKernelsGiveTheGenericPathsControls) {
  // The same closed loops with the compiled fixed-size products (Riccati recursions,
  // RK4 sensitivities) and with the generic dynamic-size code: equal controls and
  // the same fast-path decisions, single vehicle (nu 6) and formation (nu 12).
  for (const std::string name : {"step", "formation_transport"}) {
    SCOPED_TRACE(name);
    problems::Scenario s = with_plan_bounds(name);
    s.controller.N = 30;
    RtiOptions generic;
    generic.rk4.fixed_size_kernels = false;
    Loop fast(problems::build_nmpc_ocp(s), {});
    Loop slow(problems::build_nmpc_ocp(s), generic);
    for (int i = 0; i < 15; ++i) {
      core::set_fixed_size_gemm(true);
      const FeedbackInfo a = fast.step();
      core::set_fixed_size_gemm(false);
      const FeedbackInfo b = slow.step();
      core::set_fixed_size_gemm(true);
      ASSERT_EQ(a.status, core::StatusCode::success) << i;
      ASSERT_EQ(b.status, core::StatusCode::success) << i;
      EXPECT_EQ(a.fast_path, b.fast_path) << i;
      EXPECT_LT((fast.u - slow.u).lpNorm<Eigen::Infinity>(), 1e-9 * (1.0 + slow.u.lpNorm<Eigen::Infinity>())) << i;
    }
  }
}

// The structured path only: the condensed baseline's dense products go through
// Eigen's GEMM, whose blocking workspace is heap-allocated beyond 128 KB.
TEST(RtiSqp, PrepareFeedbackShiftDoNotAllocate) {
  OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING();
  for (const char* solver : {"structured"}) {
    core::Ocp ocp = step_nmpc(20);
    RtiOptions opt;
    opt.qp_solver = solver;
    RtiSqp rti(ocp, opt);
    rti.initialize_from_bounds(ocp.initial_state());
    Eigen::VectorXd x = ocp.initial_state(), u(ocp.nu());
    rti.prepare();
    rti.feedback(x, u);
    rti.shift();
    testing::AllocationScope scope;
    for (int i = 0; i < 5; ++i) {
      rti.prepare();
      rti.feedback(x, u);
      rti.shift();
    }
    EXPECT_EQ(scope.count(), 0) << solver;
  }
}

// The obstacle experiment's NMPC started `inside` metres inside the barrier (on
// the line to the sphere's center), holding that position shifted by `shift`
// along x: the barrier's rows give way (soft) or make the QP infeasible (hard)
// for the first ticks.
struct InsideBarrier {
  core::Ocp ocp;
  Eigen::VectorXd x;
  static InsideBarrier make(bool soft, double inside, double shift = 0.0) {
    problems::Scenario s = problems::load_scenario(problems::resolve_scenario("obstacle"));
    if (!soft) s.controller.soft_obstacles.reset();
    s.controller.obstacle_backoff = 0.0;
    const core::SphereObstacle& o = s.obstacles.at(0);
    Eigen::VectorXd x = s.initial_state;
    x[1] += (o.center - s.initial_state.head<3>()).norm() - o.barrier_radius() + inside;
    InsideBarrier b{problems::build_nmpc_ocp(s), x};
    Eigen::VectorXd ref = x;
    ref[0] += shift;
    b.ocp.set_state_reference(ref);
    return b;
  }
};

// Every path of the feedback after setup: the soft rows priced on the fast path,
// the interior point fallback (warm from the preparation's solution), the
// preparation's seeding solve, and elastic mode.  Each case asserts that the
// counted ticks took its path, so that a count of zero means something.
TEST(RtiSqp, SoftFastPathAndFallbackPathsDoNotAllocate) {
  OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING();
  enum class Path { soft_fast, fallback, seeded, relaxed };
  struct Case {
    const char* name;
    Path path;
    bool soft;
    double inside, shift;
    RtiOptions options;
    bool reinitialize;  // clear the predicted active set before each preparation
  };
  RtiOptions reject_sweeps;
  reject_sweeps.fast_path_kkt_tolerance = 1e-300;  // every sweep rejected: the IPM solves each tick
  const std::vector<Case> cases = {{"soft rows on the fast path", Path::soft_fast, true, 0.05, 0.0, {}, false},
                                   {"warm interior point fallback", Path::fallback, true, -0.3, 0.5, reject_sweeps, false},
                                   {"seeding in the preparation", Path::seeded, true, 0.05, 0.0, {}, true},
                                   {"elastic mode", Path::relaxed, false, 0.05, 0.0, {}, false}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    InsideBarrier b = InsideBarrier::make(c.soft, c.inside, c.shift);
    RtiSqp rti(b.ocp, c.options);
    rti.initialize_from_bounds(b.x);
    Eigen::VectorXd x = b.x, u(b.ocp.nu()), next(b.ocp.nx());
    integrators::Rk4 rk4(b.ocp.model());
    int fast_soft = 0, fallback = 0, seeded = 0, relaxed = 0;
    auto tick = [&](bool counted) {
      if (c.reinitialize) rti.initialize_from_bounds(x);
      const PrepareInfo prep = rti.prepare();
      const FeedbackInfo info = rti.feedback(x, u);
      if (counted) {
        fast_soft += info.fast_path && info.max_slack > 0.0;
        fallback += !info.fast_path && info.qp_iterations > 0 && info.source == ControlSource::optimal;
        seeded += prep.seed_qp_iterations > 0;
        relaxed += info.source == ControlSource::relaxed;
      }
      rk4.step(x, u, b.ocp.parameters(), b.ocp.time_steps()[0], next);
      x = next;
      rti.shift();
    };
    tick(false);
    long count = 0;
    {
      testing::AllocationScope scope;
      for (int i = 0; i < 3; ++i) tick(true);
      count = scope.count();
    }
    EXPECT_EQ(count, 0);
    const int hits = c.path == Path::soft_fast  ? fast_soft
                     : c.path == Path::fallback ? fallback
                     : c.path == Path::seeded   ? seeded
                                                : relaxed;
    EXPECT_GE(hits, c.path == Path::fallback ? 3 : 1) << "the counted ticks did not take the path";
  }
}

TEST(RtiSqp, NanStateGivesFallbackAndTheNextStepSucceeds) {
  Loop loop(20);
  for (int i = 0; i < 5; ++i) loop.step();
  loop.rti.prepare();
  Eigen::VectorXd bad = loop.x;
  bad[4] = std::numeric_limits<double>::quiet_NaN();
  const FeedbackInfo info = loop.rti.feedback(bad, loop.u);
  EXPECT_EQ(info.status, core::StatusCode::nan_detected);
  EXPECT_EQ(info.nan_origin, core::NanOrigin::input);
  EXPECT_EQ(info.source, ControlSource::shifted_previous);
  EXPECT_TRUE(loop.u.allFinite());
  EXPECT_TRUE((loop.u.array() <= loop.ocp.input_upper().array()).all());
  loop.rti.prepare();
  EXPECT_EQ(loop.rti.feedback(loop.x, loop.u).status, core::StatusCode::success);
}

TEST(RtiSqp, InfeasibleQpIsSolvedRelaxedAndRecovers) {
  problems::Scenario s = with_plan_bounds("step");
  core::Ocp ocp = problems::build_nmpc_ocp(s);
  RtiSqp rti(ocp);
  rti.initialize_from_bounds(ocp.initial_state());
  Eigen::VectorXd u(ocp.nu());
  rti.prepare();
  ASSERT_EQ(rti.feedback(ocp.initial_state(), u).status, core::StatusCode::success);
  rti.shift();
  // A measured velocity far beyond the velocity bound: no input brings it back in one step.
  Eigen::VectorXd x = ocp.initial_state();
  const int v = ocp.model().group("v").offset;
  ASSERT_TRUE(std::isfinite(ocp.state_upper()[v]));
  x[v] = ocp.state_upper()[v] + 5.0;
  rti.prepare();
  const FeedbackInfo info = rti.feedback(x, u);
  // Not open loop: the QP with its state rows relaxed (elastic mode) gives the control.
  EXPECT_EQ(info.status, core::StatusCode::success) << info.message;
  EXPECT_EQ(info.source, ControlSource::relaxed);
  EXPECT_STREQ(info.message, "QP infeasible: solved with its state and path rows relaxed");
  EXPECT_GT(info.max_slack, 1.0);  // the velocity bound is 5 m/s away
  EXPECT_TRUE(u.allFinite());
  EXPECT_TRUE(u.cwiseAbs().maxCoeff() > 0.0);
  rti.prepare();
  EXPECT_EQ(rti.feedback(ocp.initial_state(), u).status, core::StatusCode::success);
}

}  // namespace
}  // namespace ocplab::backends::rti
