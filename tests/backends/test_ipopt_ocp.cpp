// Ipopt as an OCP backend on small free-flyer problems, both transcriptions.
#include <gtest/gtest.h>

#include <limits>
#include <memory>

#include "tests/support/step_bounds.hpp"
#include "backends/solver.hpp"
#include "core/costs.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/costs.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/freeflyer/vehicle.hpp"
#include "problems/scenario.hpp"

namespace ocplab::backends {
namespace {

using problems::freeflyer::FreeFlyerModel;

Eigen::VectorXd state(double px, double py, double pz) {
  Eigen::VectorXd x = Eigen::VectorXd::Zero(13);
  x << px, py, pz, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0;
  return x;
}

/// A short step of the thesis's kind: 1 m along y in 10 s, inputs bounded by eq. 6.2's
/// 4000 rpm (at most 0.082 m/s^2 along y, so rest-to-rest needs at least 7 s) and |v| <= 0.4.
core::Ocp step_ocp(int knots, bool obstacle = false, bool bounded = true) {
  const auto assembly = problems::freeflyer::single_configuration();
  auto model = std::make_shared<FreeFlyerModel>(FreeFlyerModel::for_assembly(assembly));
  const std::vector<double> p = model->parameters(assembly);
  core::Ocp ocp(model, p, knots - 1, 10.0 / (knots - 1));
  ocp.set_initial_state(state(0, 0, 5));
  ocp.set_goal(state(0, 1, 5));
  ocp.set_state_reference(state(0, 1, 5));
  problems::freeflyer::add_lqr_tracking_cost(ocp, 10.0, 400.0, 100.0, 10.0, core::AttitudeResidual::raw);
  if (!bounded) return ocp;
  ocplab::testing::set_step_bounds(ocp, assembly);
  if (obstacle) ocp.add_obstacle(core::SphereObstacle::fixed(Eigen::Vector3d(0.0, 0.5, 5.05), 0.1, 0.05, 0.1), "p");
  return ocp;
}

core::Trajectory hold_guess(const core::Ocp& ocp) {
  core::Trajectory g;
  g.x = ocp.initial_state().replicate(1, ocp.horizon() + 1);
  // Straight line in y, so that the obstacle problem starts on one side.
  for (int k = 0; k <= ocp.horizon(); ++k) {
    g.x(1, k) = static_cast<double>(k) / ocp.horizon();
    g.x(0, k) = 0.02;
  }
  g.u = Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon());
  return g;
}

/// Solves the step with both transcriptions and returns the largest state difference.
double transcription_gap(int knots, double* cost_ms = nullptr) {
  const core::Ocp ocp = step_ocp(knots, false, false);  // smooth optimum: no active bounds
  OcpResult results[2];
  const char* names[2] = {"multiple_shooting", "collocation"};
  for (int i = 0; i < 2; ++i) {
    auto solver = make_solver("ipopt", {.transcription = names[i]});
    results[i] = solver->solve(ocp, hold_guess(ocp));
    EXPECT_TRUE(results[i].summary.status.ok()) << names[i] << ": " << results[i].summary.full_report();
    EXPECT_LE(results[i].summary.c_max, 1e-6) << names[i];
    EXPECT_LE(ocp.constraint_violation(results[i].trajectory.x, results[i].trajectory.u), 1e-6);
    EXPECT_NEAR(results[i].trajectory.x(1, ocp.horizon()), 1.0, 1e-8);
  }
  if (cost_ms) *cost_ms = results[0].summary.cost;
  return (results[0].trajectory.x - results[1].trajectory.x).cwiseAbs().maxCoeff();
}

TEST(IpoptOcp, BothTranscriptionsConvergeToTheSameTrajectory) {
  // The gap between RK4 shooting (inputs held per interval) and Hermite-Simpson
  // (inputs continuous) is a discretization error: it shrinks as dt is halved.
  const double coarse = transcription_gap(21);
  const double fine = transcription_gap(41);
  const double finer = transcription_gap(81);
  EXPECT_LT(fine, 0.6 * coarse) << coarse << " " << fine;
  EXPECT_LT(finer, 0.6 * fine) << fine << " " << finer;
  EXPECT_LT(finer, 5e-3);
}

TEST(IpoptOcp, ObstacleClearanceIsRespectedAtEveryKnot) {
  const core::Ocp ocp = step_ocp(61, true);
  for (const char* t : {"multiple_shooting", "collocation"}) {
    auto solver = make_solver("ipopt", {.transcription = t});
    const OcpResult r = solver->solve(ocp, hold_guess(ocp));
    ASSERT_TRUE(r.summary.status.ok()) << t << ": " << r.summary.full_report();
    EXPECT_GE(ocp.min_obstacle_clearance(r.trajectory.x), -1e-6) << t;
  }
}

TEST(IpoptOcp, WarmStartAtTheOptimumTakesAtMostOneIteration) {
  const core::Ocp ocp = step_ocp(31);
  auto solver = make_solver("ipopt", {.options = {{"warm_start", "true"}}});
  const OcpResult cold = solver->solve(ocp, hold_guess(ocp));
  ASSERT_TRUE(cold.summary.status.ok());
  const OcpResult warm = solver->solve(ocp, cold.trajectory, &cold);
  ASSERT_TRUE(warm.summary.status.ok()) << warm.summary.brief_report();
  EXPECT_LE(warm.summary.iterations, 1);
  EXPECT_GT(cold.summary.iterations, 3);
}

TEST(IpoptOcp, StartInsideAnObstacleIsAnInvalidInputNotACrash) {
  core::Ocp ocp = step_ocp(21);
  ocp.add_obstacle(core::SphereObstacle::fixed(Eigen::Vector3d(0.0, 0.0, 5.0), 0.5, 0.1, 0.1), "p");
  auto solver = make_solver("ipopt");
  const OcpResult r = solver->solve(ocp, hold_guess(ocp));
  EXPECT_EQ(r.summary.status.code, core::StatusCode::invalid_input);
  EXPECT_NE(r.summary.status.message.find("obstacles[0]"), std::string::npos) << r.summary.status.message;
  // A failure does not stick: the next good problem succeeds.
  const core::Ocp good = step_ocp(21);
  EXPECT_TRUE(solver->solve(good, hold_guess(good)).summary.status.ok());
}

TEST(IpoptOcp, UnreachableGoalEndsInAnInfeasibilityStatus) {
  core::Ocp ocp = step_ocp(11);  // 1 m in 3 s is beyond the input bounds (7 s at least)
  ocp.set_time_steps(std::vector<double>(10, 0.3));
  auto solver = make_solver("ipopt", {.options = {{"max_iter", "500"}}});
  const OcpResult r = solver->solve(ocp, hold_guess(ocp));
  EXPECT_FALSE(r.summary.status.ok());
  EXPECT_TRUE(r.summary.status.code == core::StatusCode::locally_infeasible ||
              r.summary.status.code == core::StatusCode::no_progress)
      << core::describe(r.summary.status);
}

TEST(IpoptOcp, BadOptionsAndNamesAreRejectedWithTheFieldNamed) {
  try {
    (void)make_solver("ipopt", {.options = {{"tol", "-1"}}});
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "planner.options.tol");
  }
  try {
    (void)make_solver("ipopt", {.options = {{"max_iter", "many"}}});
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "planner.options.max_iter");
  }
  EXPECT_THROW((void)make_solver("snopt"), core::ValidationError);
  EXPECT_THROW((void)make_solver("ipopt", {.transcription = "pseudospectral"}), core::ValidationError);
}

// Ipopt checks at the starting point (point_perturbation_radius 0): its default random
// perturbation of radius 10 moves the quaternions far off the unit sphere, where its
// forward differences of the strongly curved dynamics exceed its own tolerance.
TEST(IpoptOcp, IpoptsOwnDerivativeCheckerPassesOnASmallScenario) {
  // The shipped one-obstacle scenario, cut to 5 knots (bounds, goal, obstacle and cost intact).
  problems::Scenario s = problems::load_scenario(problems::resolve_scenario("obstacle"));
  s.knots = 5;
  const core::Ocp ocp = problems::build_planning_ocp(s);
  for (const char* t : {"multiple_shooting", "collocation"}) {
    auto solver = make_solver("ipopt", {.transcription = t,
                                        .options = {{"derivative_test", "second-order"},
                                                    {"hessian_approximation", "exact"},
                                                    {"max_iter", "0"},
                                                    {"point_perturbation_radius", "0.0"}}});
    const OcpResult r = solver->solve(ocp, problems::initial_guess(s, ocp));
    EXPECT_EQ(r.summary.derivative_test_errors, 0) << t << "\n" << r.summary.derivative_test_output;
  }
}

}  // namespace
}  // namespace ocplab::backends

namespace ocplab::backends {
namespace {

TEST(IpoptOcp, ProgressCallbackSeesEveryIteration) {
  const core::Ocp ocp = step_ocp(21);
  int calls = 0;
  int last = -1;
  auto solver = make_solver("ipopt", {.options = {{"hessian_approximation", "exact"}},
                                      .progress = [&](const IterationRecord& r) {
                                        ++calls;
                                        last = r.iteration;
                                      }});
  const OcpResult r = solver->solve(ocp, hold_guess(ocp));
  ASSERT_TRUE(r.summary.status.ok());
  EXPECT_EQ(last, r.summary.iterations);
  EXPECT_EQ(calls, r.summary.iterations + 1);  // iteration 0 is the starting point
}

}  // namespace
}  // namespace ocplab::backends
