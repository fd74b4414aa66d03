// ALTRO (AL-iLQR with infeasible start and active-set projection): expansions
// against finite differences, the AL updates on a problem with a known solution,
// the projection, infeasible starts, failure statuses, agreement with Ipopt.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "tests/support/step_bounds.hpp"
#include "backends/altro/altro_ocp_solver.hpp"
#include "backends/altro/altro_solver.hpp"
#include "backends/solver.hpp"
#include "core/costs.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/costs.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/freeflyer/vehicle.hpp"
#include "problems/scenario.hpp"
#include "tests/support/allocation_counter.hpp"

namespace ocplab::backends {
namespace {

using altro::AltroOptions;
using altro::AltroSolver;
using problems::freeflyer::FreeFlyerModel;
constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::VectorXd state(double px, double py, double pz) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(13);
  x << px, py, pz, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0;
  return x;
}

/// 1 m along y in 10 s with the thesis's input bound (4000 rpm) and |v| <= 0.4,
/// optionally past a small obstacle slightly above the straight line.
core::Ocp step_ocp(int knots, bool obstacle = false, double distance = 1.0, double duration = 10.0) {
  const auto assembly = problems::freeflyer::single_configuration();
  auto model = std::make_shared<FreeFlyerModel>(FreeFlyerModel::for_assembly(assembly));
  core::Ocp ocp(model, model->parameters(assembly), knots - 1, duration / (knots - 1));
  ocp.set_initial_state(state(0, 0, 5));
  ocp.set_goal(state(0, distance, 5));
  ocp.set_state_reference(state(0, distance, 5));
  problems::freeflyer::add_lqr_tracking_cost(ocp, 10.0, 400.0, 100.0, 10.0, core::AttitudeResidual::raw);
  ocplab::testing::set_step_bounds(ocp, assembly);
  if (obstacle) ocp.add_obstacle(core::SphereObstacle::fixed(Eigen::Vector3d(0.0, 0.5 * distance, 5.05), 0.1, 0.05, 0.1), "p");
  return ocp;
}

/// The straight line, moved off the obstacle's side (x = 0.3), zero inputs.
core::Trajectory line_guess(const core::Ocp& ocp, double distance = 1.0, double side = 0.0) {
  core::Trajectory g;
  g.x = ocp.initial_state().replicate(1, ocp.horizon() + 1);
  for (int k = 0; k <= ocp.horizon(); ++k) {
    const double s = static_cast<double>(k) / ocp.horizon();
    g.x(1, k) = distance * s;
    g.x(0, k) = side * std::sin(M_PI * s);
  }
  g.u = Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon());
  return g;
}

/// xdot = u (nx = nu = 1): RK4 is exact, x_{k+1} = x_k + dt u_k.
class Integrator : public core::ModelBase<Integrator> {
 public:
  std::string name() const override { return "integrator"; }
  int nx() const override { return 1; }
  int nu() const override { return 1; }
  int np() const override { return 0; }
  template <class T>
  void eval(std::span<const T> /*x*/, std::span<const T> u, std::span<const double> /*p*/, std::span<T> xdot) const {
    xdot[0] = u[0];
  }
};

/// minimize sum_k u_k^2 subject to x_0 = 0, x_N = 1 (and u <= u_max): with N
/// intervals of dt the optimum is u_k = 1/(N dt) and the goal multiplier is
/// lambda = -2 u / dt (stationarity 2 u_k + lambda dt = 0).
core::Ocp integrator_ocp(int n, double dt, double u_max = kInf) {
  auto model = std::make_shared<Integrator>();
  core::Ocp ocp(model, {}, n, dt);
  ocp.set_initial_state(Eigen::VectorXd::Zero(1));
  ocp.set_goal(Eigen::VectorXd::Ones(1));
  auto r = std::make_shared<core::TrackingResidual>(*model, std::vector<core::ResidualSegment>{{"u", 1.0}});
  ocp.add_stage_cost({"u", r, Eigen::VectorXd::Ones(1)});
  ocp.set_input_bounds(Eigen::VectorXd::Constant(1, -kInf), Eigen::VectorXd::Constant(1, u_max));
  return ocp;
}

double relative(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1.0); }

TEST(Altro, ExpansionsMatchFiniteDifferences) {
  // Gradient of every stage's augmented Lagrangian over z = [dx; u; s] (tangent
  // state, slack inputs of the infeasible phase) and the tangent-space dynamics
  // Jacobians A, B against central differences, at a point where bounds,
  // the obstacle and the slacks all contribute.
  const core::Ocp ocp = step_ocp(21, true);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::yes;
  AltroSolver solver(ocp, o);
  core::Trajectory guess = line_guess(ocp, 1.0, 0.0);
  guess.u.setConstant(0.2);  // beyond the input bound (0.15 N): the bound rows are active
  for (int k = 1; k <= ocp.horizon(); ++k) guess.x(4, k) = 0.45;  // beyond the velocity bound
  solver.initialize(guess);
  solver.set_penalty(10.0);
  ASSERT_TRUE(solver.expand());
  const int ndx = solver.ndx(), nw = solver.nw(), n = ocp.horizon();
  ASSERT_EQ(nw, 6 + 12);
  const double h = 1e-6;
  for (int k : {0, 1, 10, n}) {
    const Eigen::VectorXd x = solver.states().col(k);
    Eigen::VectorXd w = Eigen::VectorXd::Zero(nw);
    Eigen::VectorXd dx = Eigen::VectorXd::Zero(ndx), xp(13), xm(13);
    if (k < n) {
      // The iterate's inputs and slacks, reconstructed from the dynamics.
      w.head(6) = guess.u.col(k);
      Eigen::VectorXd next(13);
      solver.dynamics(k, x, w, next);
      solver.tangent().minus(solver.states().col(k + 1), next, dx);
      w.tail(12) = dx;
    }
    const altro::StageExpansion& e = solver.expansion(k);
    const int nz = k < n ? ndx + nw : ndx;
    for (int j = 0; j < nz; ++j) {
      double fp = 0.0, fm = 0.0;
      if (j < ndx) {
        dx.setZero();
        dx[j] = h;
        solver.tangent().plus(x, dx, xp);
        dx[j] = -h;
        solver.tangent().plus(x, dx, xm);
        fp = solver.stage_lagrangian(k, xp, w);
        fm = solver.stage_lagrangian(k, xm, w);
      } else {
        Eigen::VectorXd wp = w, wm = w;
        wp[j - ndx] += h;
        wm[j - ndx] -= h;
        fp = solver.stage_lagrangian(k, x, wp);
        fm = solver.stage_lagrangian(k, x, wm);
      }
      const double fd = (fp - fm) / (2 * h);
      EXPECT_NEAR(e.gz[j], fd, 1e-5 * std::max(1.0, std::abs(fd))) << "stage " << k << " z " << j;
    }
    if (k == n) continue;
    // Dynamics: column j of [A B] is d(x_{k+1} (-) xbar_{k+1}) / dz_j.
    Eigen::VectorXd base(13), pert(13), d(ndx);
    solver.dynamics(k, x, w, base);
    for (int j = 0; j < ndx + nw; ++j) {
      Eigen::VectorXd xz = x, wz = w;
      if (j < ndx) {
        dx.setZero();
        dx[j] = h;
        solver.tangent().plus(x, dx, xz);
      } else {
        wz[j - ndx] += h;
      }
      solver.dynamics(k, xz, wz, pert);
      solver.tangent().minus(pert, base, d);
      const Eigen::VectorXd column = j < ndx ? Eigen::VectorXd(e.a.col(j)) : Eigen::VectorXd(e.b.col(j - ndx));
      // Slack columns use the identity (exact at s = 0, first order in |s| otherwise).
      const double tol = j >= ndx + 6 ? 1e-2 * std::max(1.0, w.tail(12).norm()) : 1e-5;
      EXPECT_LE((d / h - column).cwiseAbs().maxCoeff(), tol) << "stage " << k << " column " << j;
    }
  }
}

TEST(Altro, BackwardPassPredictsTheRolloutToFirstOrder) {
  // The expected change alpha dV1 + alpha^2 dV2 of the backward pass matches the
  // actual change of the augmented Lagrangian along the rollout as alpha -> 0.
  const core::Ocp ocp = step_ocp(41, true);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::no;
  AltroSolver solver(ocp, o);
  solver.initialize(line_guess(ocp));
  solver.set_penalty(100.0);
  const double j0 = solver.augmented_lagrangian();
  ASSERT_TRUE(solver.expand());
  ASSERT_TRUE(solver.backward_pass(0.0));
  ASSERT_LT(solver.expected_change(1.0), 0.0);
  for (double alpha : {1e-3, 1e-4}) {
    const double actual = solver.rollout(alpha) - j0;
    EXPECT_NEAR(actual / solver.expected_change(alpha), 1.0, 2e-2) << alpha;
  }
}

TEST(Altro, MultiplierAndPenaltyUpdatesFollowEqs461And462) {
  const core::Ocp ocp = integrator_ocp(10, 0.1, 2.0);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::no;
  AltroSolver solver(ocp, o);
  solver.initialize({{}, Eigen::MatrixXd::Zero(1, 11), Eigen::MatrixXd::Zero(1, 10)});
  solver.set_penalty(3.0);
  solver.augmented_lagrangian();  // constraint values at u = 0, x = 0
  solver.update_multipliers();
  // Goal x_N - 1 = -1 (equality): lambda = 0 + mu c = -3.
  const Eigen::VectorXd last = solver.stage_multipliers(10);
  ASSERT_EQ(last.size(), 1);
  EXPECT_DOUBLE_EQ(last[0], -3.0);
  // Input bound u - 2 = -2 <= 0 (inequality): max(0, 0 + 3 (-2)) = 0.
  EXPECT_DOUBLE_EQ(solver.stage_multipliers(0)[0], 0.0);
}

TEST(Altro, AugmentedLagrangianConvergesToTheKnownSolution) {
  const int n = 10;
  const double dt = 0.1;
  const core::Ocp ocp = integrator_ocp(n, dt, 2.0);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::no;
  o.projection = false;
  o.constraint_tolerance = 1e-9;
  o.cost_tolerance = 1e-12;
  o.gradient_tolerance = 1e-12;
  o.penalty_scaling = 10.0;
  AltroSolver solver(ocp, o);
  solver.initialize({{}, Eigen::MatrixXd::Zero(1, n + 1), Eigen::MatrixXd::Zero(1, n)});
  const altro::AltroResult r = solver.solve();
  ASSERT_EQ(r.status, core::StatusCode::success) << r.message;
  const double u_star = 1.0 / (n * dt);
  EXPECT_LE((solver.inputs().array() - u_star).abs().maxCoeff(), 1e-8);
  // The multiplier estimate converges with the AL iterations (to ~1e-5 relative here).
  EXPECT_NEAR(solver.stage_multipliers(n)[0], -2.0 * u_star / dt, 2e-3);
  EXPECT_NEAR(r.cost, n * u_star * u_star, 1e-7);
  // mu grew by phi per AL iteration after the first.
  EXPECT_NEAR(r.penalty, std::pow(10.0, r.outer_iterations - 1), 1e-9 * r.penalty);
  // The inactive bound keeps a zero multiplier.
  EXPECT_EQ(solver.stage_multipliers(3)[0], 0.0);
}

TEST(Altro, GoalBeyondAnInputBoundEndsWithAClearStatus) {
  // u <= 0.8: reaching x_N = 1 in 10 steps of 0.1 s needs a mean input of 1, so the
  // goal is out of reach -> a clear failure within the AL iteration limit.
  const core::Ocp blocked = integrator_ocp(10, 0.1, 0.8);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::no;
  o.max_iterations_outer = 15;
  AltroSolver s1(blocked, o);
  s1.initialize({{}, Eigen::MatrixXd::Zero(1, 11), Eigen::MatrixXd::Zero(1, 10)});
  const altro::AltroResult r1 = s1.solve();
  EXPECT_FALSE(r1.status == core::StatusCode::success || r1.status == core::StatusCode::acceptable);
  EXPECT_TRUE(r1.status == core::StatusCode::locally_infeasible || r1.status == core::StatusCode::max_iterations)
      << core::to_string(r1.status) << ": " << r1.message;
  EXPECT_LE(r1.outer_iterations, 15);
  EXPECT_TRUE(std::isfinite(r1.cost) && std::isfinite(r1.c_max));
  EXPECT_GT(r1.c_max, 0.1);  // the goal stays 10 * 0.1 * 0.2 = 0.2 away
}

TEST(Altro, ProjectionBringsCmaxBelowItsTolerance) {
  // The AL stage stops early (projection_switch 1e-2); the projection then
  // polishes the step to 1e-8.
  const core::Ocp ocp = step_ocp(51);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::no;
  o.projection_switch = 1e-2;
  o.constraint_tolerance = 1e-8;
  AltroSolver solver(ocp, o);
  solver.initialize(line_guess(ocp));
  const altro::AltroResult r = solver.solve();
  ASSERT_EQ(r.status, core::StatusCode::success) << r.message;
  EXPECT_GE(r.projection_iterations, 1);
  EXPECT_EQ(r.message.find("projection failed"), std::string::npos) << r.message;
  EXPECT_LE(r.c_max, 1e-8);
  EXPECT_LE(ocp.constraint_violation(solver.states(), solver.inputs()), 1e-8);
  // Before the projection the AL iterate was not that feasible.
  ASSERT_FALSE(r.log.empty());
  EXPECT_GT(r.log.back().primal_infeasibility, 1e-8);
}

TEST(Altro, InfeasibleStartFromAStateGuessAroundTheObstacle) {
  const core::Ocp ocp = step_ocp(61, true);
  const core::Trajectory guess = line_guess(ocp, 1.0, 0.3);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::yes;
  AltroSolver solver(ocp, o);
  solver.initialize(guess);
  // The infeasible start begins exactly at the guessed states.
  EXPECT_LE((solver.states() - guess.x).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_TRUE(solver.infeasible_phase());
  const altro::AltroResult r = solver.solve();
  ASSERT_EQ(r.status, core::StatusCode::success) << r.message;
  EXPECT_GE(r.infeasible_iterations, 1);
  EXPECT_FALSE(solver.infeasible_phase());
  EXPECT_LE(r.c_max, 1e-5);
  EXPECT_LE(solver.max_defect(), 1e-5);
  EXPECT_GE(ocp.min_obstacle_clearance(solver.states()), -1e-5);
}

TEST(Altro, UnreachableGoalEndsWithAClearStatusWithinTheLimits) {
  // 10 m in 4 s with |v| <= 0.4: impossible.
  const core::Ocp ocp = step_ocp(41, false, 10.0, 4.0);
  auto solver = make_solver("altro", {.options = {{"max_iterations_outer", "12"}, {"max_iterations_total", "300"}}});
  const OcpResult r = solver->solve(ocp, line_guess(ocp, 10.0));
  EXPECT_TRUE(r.summary.status.code == core::StatusCode::locally_infeasible ||
              r.summary.status.code == core::StatusCode::max_iterations)
      << r.summary.brief_report() << " " << r.summary.status.message;
  EXPECT_LE(r.summary.iterations, 300);
  EXPECT_LE(r.summary.outer_iterations, 12);
  EXPECT_GT(r.summary.c_max, 1e-3);
  EXPECT_TRUE(r.trajectory.x.allFinite());
}

TEST(Altro, InfeasibleObstacleLayoutEndsWithAClearStatusWithinTheLimits) {
  // A barrier of radius 3 m across a 4 m x 4 m corridor: no way past.
  core::Ocp ocp = step_ocp(61, false, 8.0, 30.0);
  Eigen::VectorXd lo = ocp.state_lower(), hi = ocp.state_upper();
  lo.head<3>() << -2, -1, 3;
  hi.head<3>() << 2, 15, 7;
  ocp.set_state_bounds(lo, hi);
  ocp.add_obstacle(core::SphereObstacle::fixed(Eigen::Vector3d(0.0, 4.0, 5.0), 2.0, 0.5, 0.5), "p");
  auto solver = make_solver("altro", {.options = {{"max_iterations_outer", "15"}, {"max_iterations_total", "400"}}});
  const OcpResult r = solver->solve(ocp, line_guess(ocp, 8.0, 0.0));
  EXPECT_FALSE(r.summary.status.ok()) << r.summary.brief_report();
  EXPECT_NE(r.summary.status.code, core::StatusCode::internal_error) << r.summary.status.message;
  EXPECT_LE(r.summary.iterations, 400);
  EXPECT_LE(r.summary.outer_iterations, 15);
  EXPECT_TRUE(std::isfinite(r.summary.cost));
}

TEST(Altro, AgreesWithIpoptOnTheStep) {
  problems::Scenario s = problems::load_scenario(problems::resolve_scenario("step"));
  s.knots = 201;  // 20 s: the same problem, shorter (Ipopt's time, not ALTRO's, dominates this test)
  const core::Ocp ocp = problems::build_planning_ocp(s);
  const core::Trajectory guess = problems::initial_guess(s, ocp);
  const OcpResult a = make_solver("altro")->solve(ocp, guess);
  const OcpResult i = make_solver("ipopt")->solve(ocp, guess);
  ASSERT_EQ(a.summary.status.code, core::StatusCode::success) << a.summary.status.message;
  ASSERT_TRUE(i.summary.status.ok());
  EXPECT_LE(a.summary.c_max, 1e-5);
  EXPECT_LE(relative(a.summary.cost, i.summary.cost), 1e-4) << a.summary.cost << " vs " << i.summary.cost;
}

TEST(Altro, AgreesWithIpoptPastAnObstacle) {
  // With an obstacle the two may settle on different sides from the same guess
  // (different local optima); started alike -- Ipopt from ALTRO's trajectory -- Ipopt
  // stays at ALTRO's point: it is a local optimum of the same transcribed problem.
  const core::Ocp ocp = step_ocp(61, true);
  const core::Trajectory guess = line_guess(ocp, 1.0, 0.3);
  const OcpResult a = make_solver("altro")->solve(ocp, guess);
  ASSERT_EQ(a.summary.status.code, core::StatusCode::success) << a.summary.status.message;
  EXPECT_GE(ocp.min_obstacle_clearance(a.trajectory.x), -1e-5);
  const OcpResult i = make_solver("ipopt", {.options = {{"hessian_approximation", "exact"}}})->solve(ocp, a.trajectory);
  ASSERT_TRUE(i.summary.status.ok()) << i.summary.status.message;
  EXPECT_LE(relative(a.summary.cost, i.summary.cost), 1e-4) << a.summary.cost << " vs " << i.summary.cost;
  EXPECT_LE((a.trajectory.x - i.trajectory.x).cwiseAbs().maxCoeff(), 1e-2);
}

TEST(Altro, ShippedStepScenarioAt1001Knots) {
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario("step"));
  const core::Ocp ocp = problems::build_planning_ocp(s);
  const OcpResult r = make_solver("altro")->solve(ocp, problems::initial_guess(s, ocp));
  ASSERT_EQ(r.summary.status.code, core::StatusCode::success) << r.summary.status.message;
  EXPECT_LE(r.summary.c_max, 1e-5);
  EXPECT_LE(ocp.constraint_violation(r.trajectory.x, r.trajectory.u), 1e-5);
  EXPECT_NEAR(r.trajectory.x(1, ocp.horizon()), 5.0, 1e-5);
  EXPECT_GE(r.summary.outer_iterations, 1);
  EXPECT_GE(r.summary.projection_iterations, 0);
}

// Every shipped planning problem at its full 1001 knots, from the scenario's guess
// with the default options (what bench_altro times and the README claims): solved,
// every constraint met to 1e-5, and clear of every obstacle's barrier.  Optimized
// builds only: under the sanitizers' -O1 the eight take many minutes.
class AltroShippedProblem : public ::testing::TestWithParam<const char*> {};

TEST_P(AltroShippedProblem, PlansAt1001KnotsWithinTolerance) {
#ifndef NDEBUG
  GTEST_SKIP() << "optimized builds only (NDEBUG): 1001 knots take minutes without optimization";
#endif
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario(GetParam()));
  const core::Ocp ocp = problems::build_planning_ocp(s);
  ASSERT_EQ(ocp.horizon(), 1000);
  const OcpResult r = make_solver("altro")->solve(ocp, problems::initial_guess(s, ocp));
  ASSERT_EQ(r.summary.status.code, core::StatusCode::success) << r.summary.status.message;
  EXPECT_LE(r.summary.c_max, 1e-5);
  EXPECT_LE(ocp.constraint_violation(r.trajectory.x, r.trajectory.u), 1e-5);
  if (!ocp.obstacles().empty()) {
    EXPECT_GE(ocp.min_obstacle_clearance(r.trajectory.x), -1e-5);
  }
  EXPECT_TRUE(r.trajectory.x.allFinite() && r.trajectory.u.allFinite());
}

INSTANTIATE_TEST_SUITE_P(Altro, AltroShippedProblem,
                         ::testing::Values("step_unconstrained", "step", "step_payload", "obstacle", "obstacle_payload",
                                           "two_obstacles", "formation_approach", "formation_transport"));

TEST(Altro, WarmStartFromItsOwnSolutionNeedsFewIterations) {
  const core::Ocp ocp = step_ocp(41);
  auto solver = make_solver("altro");
  const OcpResult cold = solver->solve(ocp, line_guess(ocp));
  ASSERT_EQ(cold.summary.status.code, core::StatusCode::success) << cold.summary.status.message;
  const OcpResult warm = solver->solve(ocp, line_guess(ocp), &cold);
  ASSERT_EQ(warm.summary.status.code, core::StatusCode::success) << warm.summary.status.message;
  EXPECT_LE(warm.summary.iterations, 3) << warm.summary.status.message;
  EXPECT_GT(cold.summary.iterations, 5);
  EXPECT_LE(relative(warm.summary.cost, cold.summary.cost), 1e-5);
}

TEST(Altro, InnerIterationAllocatesNothing) {
  // Expansion, backward pass and rollout (the iLQR iteration) on an OCP with
  // bounds, an obstacle, slacks and a goal on the position (the goal's quaternion
  // rows go through StageTerms, which allocates; they are not part of this one).
  core::Ocp ocp = step_ocp(31, true);
  Eigen::VectorXd goal = state(0, 1, 5);
  std::vector<bool> mask(13, false);
  for (int i = 0; i < 6; ++i) mask[static_cast<std::size_t>(i)] = true;
  ocp.set_goal(goal, mask);
  AltroOptions o;
  o.infeasible_start = AltroOptions::InfeasibleStart::yes;
  AltroSolver solver(ocp, o);
  solver.initialize(line_guess(ocp, 1.0, 0.3));
  solver.set_penalty(10.0);
  solver.augmented_lagrangian();
  ASSERT_TRUE(solver.expand());  // warms up lazily sized buffers
  testing::AllocationScope scope;
  ASSERT_TRUE(solver.expand());
  ASSERT_TRUE(solver.backward_pass(1e-6));
  const double j = solver.rollout(0.5);
  // Sanitizer builds own operator new: there the count means nothing (the iteration still runs).
  if (testing::allocation_counting_available()) {
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_TRUE(std::isfinite(j));
}

TEST(Altro, OptionsAreValidatedWithTheirField) {
  try {
    make_solver("altro", {.options = {{"penalty_scalling", "2"}}});
    FAIL() << "unknown option accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("planner.options.penalty_scalling"), std::string::npos) << e.what();
  }
  try {
    make_solver("altro", {.options = {{"penalty_scaling", "1"}}});
    FAIL() << "penalty_scaling 1 accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("planner.options.penalty_scaling"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(make_solver("altro", {.options = {{"penalty_scaling", "2"}, {"max_iterations_inner", "500"},
                                                    {"max_iterations_outer", "40"}, {"constraint_tolerance", "1e-5"},
                                                    {"cost_tolerance", "1e-4"}, {"projection", "false"}}}));
}

}  // namespace
}  // namespace ocplab::backends
