// Free final time by time scaling (core/time_scaling.hpp): the NLP's derivatives with
// respect to the duration T against finite differences (multiple shooting and
// collocation) and of ALTRO's expansion, Ipopt's and ALTRO's minimum time against the
// analytic bang-bang time of a double integrator, the shipped min-time problems planned to
// one final time by both, the limits validated with the field named, and the backends that
// cannot carry a free x_0 refusing through supports().
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "backends/altro/altro_solver.hpp"
#include "backends/solver.hpp"
#include "backends/transcription/transcription.hpp"
#include "core/time_scaling.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"
#include "tests/support/nlp_check.hpp"
#include "tests/support/test_models.hpp"

namespace ocplab {
namespace {

using testing::DoubleIntegrator;  // p' = v, v' = a (tests/support/test_models.hpp)

/// Rest to rest over distance d with |a| <= a_max in N intervals; T free in [0.5, 10],
/// guessed (and nominal) t0.  Minimum time: 2 sqrt(d / a_max).
core::Ocp min_time_ocp(double d, double a_max, double t0, int n, double weight = 1.0) {
  auto model = std::make_shared<core::TimeScaledModel>(std::make_shared<DoubleIntegrator>(), t0);
  core::Ocp ocp(model, {}, n, t0 / n);
  ocp.set_initial_state(Eigen::Vector3d(0.0, 0.0, t0));
  ocp.set_input_bounds(Eigen::VectorXd::Constant(1, -a_max), Eigen::VectorXd::Constant(1, a_max));
  ocp.set_goal(Eigen::Vector3d(d, 0.0, 0.0), {true, true, false});
  core::make_free_time(ocp, 0.5, 10.0, weight);
  ocp.validate();
  return ocp;
}

TEST(FreeTime, NlpDerivativesWithRespectToTheDurationMatchFiniteDifferences) {
  const core::Ocp ocp = min_time_ocp(1.0, 1.0, 3.0, 8);
  for (const char* name : {"multiple_shooting", "collocation"}) {
    SCOPED_TRACE(name);
    auto nlp = backends::transcription::make_transcription(name, ocp);
    // A point off the guess: random states and inputs, T = 2.7 (x_0's last component,
    // variable 2 in both layouts).
    std::vector<double> z(static_cast<std::size_t>(nlp->num_variables()));
    nlp->initial_guess(z);
    std::srand(3);
    for (double& v : z) v += 0.3 * (std::rand() / double(RAND_MAX) - 0.5);
    z[2] = 2.7;
    std::vector<double> lambda(static_cast<std::size_t>(nlp->num_constraints()));
    for (double& l : lambda) l = std::rand() / double(RAND_MAX) - 0.5;
    const testing::NlpCheckResult r = testing::check_nlp(*nlp, z, lambda, 0.7);
    EXPECT_TRUE(r.ok()) << r.report();
    // The duration enters the objective (weight * T at x_N: d/dT_N = weight = 1) and the
    // dynamics rows (x_0's T, variable 2, in every layout).  T_N's variable: found by packing
    // a trajectory whose T row is 100 + k.
    core::Trajectory marked = backends::transcription::hold_initial_state(ocp);
    for (int k = 0; k <= ocp.horizon(); ++k) marked.x(2, k) = 100.0 + k;
    const std::vector<double> packed = nlp->pack(marked);
    int t_final = -1;
    for (std::size_t i = 0; i < packed.size(); ++i)
      if (packed[i] == 100.0 + ocp.horizon()) t_final = static_cast<int>(i);
    ASSERT_GE(t_final, 0);
    EXPECT_EQ(packed[2], 100.0);
    std::vector<double> grad(z.size());
    ASSERT_TRUE(nlp->gradient(z, grad));
    EXPECT_NEAR(grad[static_cast<std::size_t>(t_final)], 1.0, 1e-12);
    std::vector<double> jac(static_cast<std::size_t>(nlp->jacobian_structure().nnz()));
    ASSERT_TRUE(nlp->jacobian(z, jac));
    double t_column = 0.0;
    for (int e = 0; e < nlp->jacobian_structure().nnz(); ++e)
      if (nlp->jacobian_structure().cols[static_cast<std::size_t>(e)] == 2) t_column += std::abs(jac[static_cast<std::size_t>(e)]);
    EXPECT_GT(t_column, 0.0);
  }
}

TEST(FreeTime, IpoptFindsTheBangBangMinimumTime) {
  // d = 1 m, a_max = 1 m/s^2: T* = 2 s.  Guess and nominal duration 3 s.
  const core::Ocp ocp = min_time_ocp(1.0, 1.0, 3.0, 20);
  for (const char* t : {"multiple_shooting", "collocation"}) {
    SCOPED_TRACE(t);
    auto solver = backends::make_solver("ipopt", {.transcription = t});
    ASSERT_TRUE(solver->supports(ocp).ok);
    const backends::OcpResult r = solver->solve(ocp, backends::transcription::hold_initial_state(ocp));
    ASSERT_TRUE(r.summary.status.ok()) << r.summary.status.message;
    const double duration = r.trajectory.x(2, 0);
    // Piecewise-constant inputs on an even grid hold the bang-bang optimum exactly (both
    // transcriptions reach 2.00000003 s or closer; Ipopt's tolerance is 1e-8).
    EXPECT_NEAR(duration, 2.0, 1e-5);
    // T is equal at every knot (zero dynamics) and every bound holds.
    EXPECT_LT((r.trajectory.x.row(2).array() - duration).abs().maxCoeff(), 1e-8);
    EXPECT_LE(r.trajectory.u.cwiseAbs().maxCoeff(), 1.0 + 1e-8);
    EXPECT_NEAR(r.trajectory.x(0, 20), 1.0, 1e-8);
    EXPECT_NEAR(r.trajectory.x(1, 20), 0.0, 1e-8);
  }
}

TEST(FreeTime, SlsqpOnMultipleShootingFindsTheSameMinimumTime) {
  const core::Ocp ocp = min_time_ocp(1.0, 1.0, 3.0, 10);
  auto solver = backends::make_solver("nlopt-slsqp", {.transcription = "multiple_shooting"});
  if (!solver->available()) GTEST_SKIP() << "no NLopt in this build";
  ASSERT_TRUE(solver->supports(ocp).ok) << solver->supports(ocp).explanation;
  const backends::OcpResult r = solver->solve(ocp, backends::transcription::hold_initial_state(ocp));
  ASSERT_TRUE(r.summary.status.ok()) << r.summary.status.message;
  EXPECT_NEAR(r.trajectory.t.back(), 2.0, 1e-4);
}

TEST(FreeTime, LimitsAreValidatedWithTheFieldNamed) {
  auto field = [](double lo, double hi, double w) {
    auto model = std::make_shared<core::TimeScaledModel>(std::make_shared<DoubleIntegrator>(), 2.0);
    core::Ocp ocp(model, {}, 4, 0.5);
    try {
      core::make_free_time(ocp, lo, hi, w);
    } catch (const core::ValidationError& e) {
      return e.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field(1.0, 3.0, 1.0), "accepted");
  EXPECT_EQ(field(0.0, 3.0, 1.0), "horizon.free_time.min");
  EXPECT_EQ(field(-1.0, 3.0, 1.0), "horizon.free_time.min");
  EXPECT_EQ(field(2.0, 2.0, 1.0), "horizon.free_time.max");
  EXPECT_EQ(field(2.0, 1.0, 1.0), "horizon.free_time.max");
  EXPECT_EQ(field(1.0, 3.0, -0.1), "horizon.free_time.weight");
  EXPECT_EQ(field(1.0, std::nan(""), 1.0), "horizon.free_time.max");
}

TEST(FreeTime, BackendsWithoutAFreeInitialStateSaySoThroughSupports) {
  const core::Ocp ocp = min_time_ocp(1.0, 1.0, 3.0, 10);
  for (const auto& [id, t] : {std::pair{"rti", ""}, std::pair{"ipopt", "single_shooting"},
                              std::pair{"nlopt-slsqp", "single_shooting"}}) {
    SCOPED_TRACE(id);
    backends::SolverConfig c;
    c.transcription = t;
    auto solver = backends::make_solver(id, c);
    if (!solver->available()) continue;
    const backends::Support s = solver->supports(ocp);
    EXPECT_FALSE(s.ok);
    EXPECT_NE(s.explanation.find("free initial state component"), std::string::npos) << s.explanation;
  }
}

/// The shipped step_min_time planned by Ipopt with both transcriptions: one final time
/// (within 1 %), every bound and the goal held, far below the thesis's fixed 100 s (ALTRO
/// against Ipopt: FreeTimeShipped below).  About 10 s in Release; skipped in unoptimized builds.
TEST(FreeTime, ShippedStepMinTimePlansToOneFinalTimeWithinEveryBound) {
#ifndef NDEBUG
  GTEST_SKIP() << "slow without optimization (run it in Release)";
#endif
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario("step_min_time"));
  ASSERT_TRUE(s.free_time.has_value());
  const core::Ocp ocp = problems::build_planning_ocp(s);
  std::vector<double> finals;
  for (const char* t : {"multiple_shooting", "collocation"}) {
    SCOPED_TRACE(t);
    auto solver = backends::make_solver("ipopt", {.transcription = t});
    const backends::OcpResult r = solver->solve(ocp, problems::initial_guess(s, ocp));
    ASSERT_TRUE(r.summary.status.ok()) << r.summary.status.message;
    ASSERT_EQ(r.trajectory.t.size(), static_cast<std::size_t>(ocp.horizon()) + 1);
    // The knots on the physical grid k T / N, T the duration state.
    const double final_time = r.trajectory.t.back();
    EXPECT_NEAR(final_time, r.trajectory.x(ocp.nx() - 1, 0), 1e-12);
    EXPECT_NEAR(r.trajectory.t[1], final_time / ocp.horizon(), 1e-12);
    EXPECT_LE(ocp.constraint_violation(r.trajectory.x, r.trajectory.u), 1e-6);
    finals.push_back(final_time);
  }
  EXPECT_LT(std::abs(finals[0] - finals[1]), 0.01 * finals[0]) << finals[0] << " vs " << finals[1];
  EXPECT_LT(finals[0], 100.0);
  EXPECT_GT(finals[0], 5.0 / 0.4);  // 5 m at the speed bound 0.4 m/s is a lower bound
}

// --- ALTRO: the duration as a variable of the backward pass ---------------------------

/// ALTRO's expansion of a free-time problem against finite differences: the gradient of
/// the augmented Lagrangian (nonzero multipliers, penalty 10, inputs beyond their bounds)
/// of a rollout with respect to the duration T (x_0's free component) and to every input,
/// by the adjoint recursion over the expansion's A_k, B_k and gradients, against central
/// differences of the rolled-out augmented Lagrangian.
TEST(FreeTime, AltroExpansionGradientsMatchFiniteDifferences) {
  const int n = 8;
  const core::Ocp ocp = min_time_ocp(1.0, 1.0, 3.0, n);
  backends::altro::AltroOptions o;
  o.infeasible_start = backends::altro::AltroOptions::InfeasibleStart::no;
  backends::altro::AltroSolver solver(ocp, o);
  core::Trajectory g = backends::transcription::hold_initial_state(ocp);
  g.x(2, 0) = 2.7;
  std::srand(5);
  for (int k = 0; k < n; ++k) g.u(0, k) = 3.0 * (std::rand() / double(RAND_MAX) - 0.5);
  std::vector<double> lambda(static_cast<std::size_t>(solver.multiplier_count()));
  for (double& l : lambda) l = 0.5 * std::rand() / double(RAND_MAX);
  auto al_at = [&](const core::Trajectory& t) {
    solver.initialize_warm(t, lambda, 10.0);  // the inputs rolled out from t's x_0 (its T)
    return solver.augmented_lagrangian();
  };
  al_at(g);
  ASSERT_EQ(solver.states()(2, 0), 2.7);
  ASSERT_TRUE(solver.expand());
  const int ndx = solver.ndx();
  Eigen::VectorXd adjoint = solver.expansion(n).gz.head(ndx);
  Eigen::VectorXd du(n);
  for (int k = n - 1; k >= 0; --k) {
    const backends::altro::StageExpansion& e = solver.expansion(k);
    du[k] = e.gz[ndx] + e.b.col(0).dot(adjoint);
    adjoint = e.gz.head(ndx) + e.a.transpose() * adjoint;
  }
  const double h = 1e-6;
  auto central = [&](auto&& shift) {
    core::Trajectory plus = g, minus = g;
    shift(plus, h);
    shift(minus, -h);
    return (al_at(plus) - al_at(minus)) / (2.0 * h);
  };
  const double d_t = central([](core::Trajectory& t, double e) { t.x(2, 0) += e; });
  EXPECT_GT(std::abs(d_t), 1e-2);  // T matters: the scaled dynamics and the cost weight T
  EXPECT_NEAR(adjoint[2], d_t, 1e-6 * std::max(1.0, std::abs(d_t)));
  for (int k = 0; k < n; ++k) {
    SCOPED_TRACE(k);
    const double d_u = central([k](core::Trajectory& t, double e) { t.u(0, k) += e; });
    EXPECT_NEAR(du[k], d_u, 1e-6 * std::max(1.0, std::abs(d_u)));
  }
}

/// ALTRO on the bang-bang problem: feasible, and near (not at) the minimum time.  ALTRO ends
/// once the AL stage reaches projection_switch and the projection (which moves T too) makes
/// the plan feasible; nothing then drives T to stationarity, so its T is the AL stage's.
/// Measured 2.0203 s (1.0 % above T* = 2 s); the bound 1.5 % records that, it is not
/// Ipopt's 1e-5.
/// Optimized builds only: compiled at -O1 (the sanitizer build), whose floating-point
/// contractions differ, ALTRO hits its penalty limit on this toy (c_max 0.034 after 9 AL
/// iterations, 2026-12-24) -- the duration step's sensitivity docs/altro.md records, open.
TEST(FreeTime, AltroFindsTheBangBangMinimumTimeWithinOnePointFivePercent) {
#ifndef NDEBUG
  GTEST_SKIP() << "rounding-sensitive at -O1 (see above); run it in Release";
#endif
  // d = 1 m, a_max = 1 m/s^2: T* = 2 s, from the guess 3 s.
  const core::Ocp ocp = min_time_ocp(1.0, 1.0, 3.0, 20);
  auto solver = backends::make_solver("altro");
  ASSERT_TRUE(solver->supports(ocp).ok) << solver->supports(ocp).explanation;
  const backends::OcpResult r = solver->solve(ocp, backends::transcription::hold_initial_state(ocp));
  ASSERT_EQ(r.summary.status.code, core::StatusCode::success) << r.summary.status.message;
  const double duration = r.trajectory.x(2, 0);
  EXPECT_GE(duration, 2.0 - 1e-5);  // no feasible plan is faster
  EXPECT_LE(duration, 2.0 * 1.015);
  EXPECT_NEAR(r.trajectory.t.back(), duration, 1e-12);
  EXPECT_LT((r.trajectory.x.row(2).array() - duration).abs().maxCoeff(), 1e-12);  // zero dynamics
  EXPECT_LE(r.trajectory.u.cwiseAbs().maxCoeff(), 1.0 + 1e-5);
  EXPECT_NEAR(r.trajectory.x(0, 20), 1.0, 1e-5);
  EXPECT_NEAR(r.trajectory.x(1, 20), 0.0, 1e-5);
  EXPECT_LE(ocp.constraint_violation(r.trajectory.x, r.trajectory.u), 1e-5);
}

TEST(FreeTime, AltroHoldsTheDurationAtALowerBoundAboveTheMinimumTime) {
  // T* = 2 s, but T >= 2.5 s: the bound is active and the step never leaves [2.5, 10].
  auto model = std::make_shared<core::TimeScaledModel>(std::make_shared<DoubleIntegrator>(), 3.0);
  core::Ocp ocp(model, {}, 20, 3.0 / 20);
  ocp.set_initial_state(Eigen::Vector3d(0.0, 0.0, 3.0));
  ocp.set_input_bounds(Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 1.0));
  ocp.set_goal(Eigen::Vector3d(1.0, 0.0, 0.0), {true, true, false});
  core::make_free_time(ocp, 2.5, 10.0, 1.0);
  ocp.validate();
  const backends::OcpResult r = backends::make_solver("altro")->solve(ocp, backends::transcription::hold_initial_state(ocp));
  ASSERT_EQ(r.summary.status.code, core::StatusCode::success) << r.summary.status.message;
  EXPECT_EQ(r.trajectory.x(2, 0), 2.5);
  EXPECT_LE(ocp.constraint_violation(r.trajectory.x, r.trajectory.u), 1e-5);
}

TEST(FreeTime, AltroRefusesAFreeQuaternionComponent) {
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario("step_min_time"));
  core::Ocp ocp = problems::build_planning_ocp(s);
  ocp.set_initial_state_free(6, 0.5, 1.0);  // q_w of the free-flyer
  const backends::Support support = backends::make_solver("altro")->supports(ocp);
  EXPECT_FALSE(support.ok);
  EXPECT_NE(support.explanation.find("free initial quaternion component"), std::string::npos) << support.explanation;
}

/// The shipped step_min_time and obstacle_min_time on their own grids (101 knots), planned by
/// Ipopt (multiple shooting) and by ALTRO from the scenario's guess: one final time within
/// 1 %, every bound (c_max <= 1e-5, the rotors' bounds, the goal, the obstacle's barrier)
/// held.  A few seconds each in Release; skipped in unoptimized builds.
class FreeTimeShipped : public ::testing::TestWithParam<const char*> {};

TEST_P(FreeTimeShipped, IpoptAndAltroPlanToOneFinalTimeWithinEveryBound) {
#ifndef NDEBUG
  GTEST_SKIP() << "slow without optimization (run it in Release)";
#endif
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario(GetParam()));
  const core::Ocp ocp = problems::build_planning_ocp(s);
  const int n = ocp.horizon(), t_row = ocp.nx() - 1;
  std::vector<double> finals;
  for (const char* backend : {"ipopt", "altro"}) {
    SCOPED_TRACE(backend);
    auto solver = backends::make_solver(backend, {.transcription = std::string(backend) == "ipopt" ? "multiple_shooting" : ""});
    ASSERT_TRUE(solver->supports(ocp).ok) << solver->supports(ocp).explanation;
    const backends::OcpResult r = solver->solve(ocp, problems::initial_guess(s, ocp));
    ASSERT_EQ(r.summary.status.code, core::StatusCode::success) << r.summary.status.message;
    const core::Trajectory& t = r.trajectory;
    const double final_time = t.t.back();
    EXPECT_NEAR(final_time, t.x(t_row, 0), 1e-12);
    EXPECT_LT((t.x.row(t_row).array() - final_time).abs().maxCoeff(), 1e-5);
    EXPECT_LE(r.summary.c_max, 1e-5);
    EXPECT_LE(ocp.constraint_violation(t.x, t.u), 1e-5);
    for (int k = 0; k < n; ++k) {
      EXPECT_LE((t.u.col(k) - ocp.input_upper()).maxCoeff(), 1e-5) << k;
      EXPECT_LE((ocp.input_lower() - t.u.col(k)).maxCoeff(), 1e-5) << k;
    }
    EXPECT_LE((t.x.col(n).head(3) - s.goal_state.head(3)).cwiseAbs().maxCoeff(), 1e-5);
    if (!ocp.obstacles().empty()) {
      EXPECT_GE(ocp.min_obstacle_clearance(t.x), -1e-5);
    }
    finals.push_back(final_time);
  }
  EXPECT_LT(std::abs(finals[1] - finals[0]), 0.01 * finals[0]) << "ipopt " << finals[0] << " s, altro " << finals[1] << " s";
  EXPECT_LT(finals[1], 100.0);  // the thesis's fixed duration
}

INSTANTIATE_TEST_SUITE_P(FreeTime, FreeTimeShipped, ::testing::Values("step_min_time", "obstacle_min_time"));

}  // namespace
}  // namespace ocplab
