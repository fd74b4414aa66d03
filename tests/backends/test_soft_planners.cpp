// Soft constraints in the planners: Ipopt (slack variables in every transcription,
// transcription::SoftTranscription; nlopt-slsqp shares them) and ALTRO (the exact
// penalty in its augmented Lagrangian).  On a double integrator with a velocity bound
// below the initial velocity (hard: infeasible; soft: the least violation, known in
// closed form) and on the planar slalom (a soft obstacle: exact with a high price, cut
// with a low one, the reported cost the trajectory's cost plus its penalty).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>

#include "../support/nlp_check.hpp"
#include "backends/solver.hpp"
#include "backends/transcription/collocation.hpp"
#include "backends/transcription/soft_transcription.hpp"
#include "core/costs.hpp"
#include "problems/scenario.hpp"
#include "tests/support/test_models.hpp"

namespace ocplab::backends {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using testing::DoubleIntegrator;  // p' = v, v' = a (tests/support/test_models.hpp)

/// minimize sum_k a_k^2 from v_0 = 2 with |a| <= 1 and v <= 1 at k = 1..N (dt 0.25):
/// infeasible for k = 1..3.  Soft with a price above the input cost's marginal value,
/// the least violation brakes at a = -1 until v = 1: v_k = 2 - k/4, slacks 0.75, 0.5,
/// 0.25 at the knots (and 0.875, 0.625, 0.375, 0.125 at collocation's midpoints).
core::Ocp braking_ocp(std::optional<core::SoftPenalty> soft) {
  auto model = std::make_shared<DoubleIntegrator>();
  core::Ocp ocp(model, {}, 12, 0.25);
  Eigen::VectorXd x0(2);
  x0 << 0.0, 2.0;
  ocp.set_initial_state(x0);
  auto r = std::make_shared<core::TrackingResidual>(*model, std::vector<core::ResidualSegment>{{"u", 1.0}});
  ocp.add_stage_cost({"u", r, Eigen::VectorXd::Ones(1)});
  ocp.set_input_bounds(Eigen::VectorXd::Constant(1, -1.0), Eigen::VectorXd::Constant(1, 1.0));
  Eigen::VectorXd lo(2), hi(2);
  lo << -kInf, -kInf;
  hi << kInf, 1.0;
  ocp.set_state_bounds(lo, hi);
  ocp.set_state_bounds_soft(soft);
  return ocp;
}

core::Trajectory hold(const core::Ocp& ocp) {
  core::Trajectory g;
  g.x = ocp.initial_state().replicate(1, ocp.horizon() + 1);
  g.u = Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon());
  return g;
}

/// The planar slalom at 41 knots of 0.5 s, its obstacle soft when given.
problems::Scenario slalom(std::optional<core::SoftPenalty> soft) {
  problems::Scenario s = problems::load_scenario(problems::resolve_scenario("planar_slalom"));
  s.knots = 41;
  s.dt = 0.5;
  s.planner.soft_obstacles = soft;
  return s;
}

OcpResult plan(const problems::Scenario& s, const core::Ocp& ocp, const std::string& backend,
               const std::string& transcription = "") {
  SolverConfig config;
  config.transcription = transcription;
  return make_solver(backend, config)->solve(ocp, problems::initial_guess(s, ocp));
}

double relative_states(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).lpNorm<Eigen::Infinity>() / std::max(1.0, b.lpNorm<Eigen::Infinity>());
}

struct Case {
  const char* backend;
  const char* transcription;
};
const Case kIpoptRuns[] = {{"ipopt", "multiple_shooting"}, {"ipopt", "collocation"}, {"ipopt", "single_shooting"}};

// --- The slack NLP's derivatives ------------------------------------------------

TEST(SoftPlanners, SlackNlpDerivativesMatchFiniteDifferences) {
  // Every transcription with soft state bounds and a soft obstacle, at a point that
  // violates both, with multipliers on every row: gradient, Jacobian and Hessian.
  problems::Scenario s = slalom(core::SoftPenalty{3.0, 2.0});
  s.knots = 6;
  s.planner.soft_state_bounds = core::SoftPenalty{5.0, 7.0};
  s.bounds.state_upper[3] = 0.05;  // vx <= 0.05 m/s
  s.bounds.state_lower[3] = -0.05;
  const core::Ocp ocp = problems::build_planning_ocp(s);
  for (const char* name : {"multiple_shooting", "collocation", "single_shooting"}) {
    SCOPED_TRACE(name);
    const auto nlp = transcription::make_transcription(name, ocp);
    ASSERT_GT(nlp->slack_count(), 0);
    core::Trajectory guess = problems::initial_guess(s, ocp);
    guess.u.setConstant(0.3);
    guess.x.row(3).setConstant(0.2);  // beyond the soft velocity bound
    nlp->set_guess(guess);
    std::vector<double> z(static_cast<std::size_t>(nlp->num_variables()));
    nlp->initial_guess(z);
    // (single shooting simulates its states from the inputs: the guess's are not used)
    if (std::string(name) != "single_shooting") {
      EXPECT_GT(nlp->max_slack(z), 0.0);
    }
    for (std::size_t i = z.size() - static_cast<std::size_t>(nlp->slack_count()); i < z.size(); ++i) z[i] += 0.1;
    std::vector<double> lambda(static_cast<std::size_t>(nlp->num_constraints()));
    for (std::size_t i = 0; i < lambda.size(); ++i) lambda[i] = 0.3 + 0.01 * static_cast<double>(i % 7);
    testing::NlpCheckOptions o;
    o.tolerance = 1e-5;
    const testing::NlpCheckResult r = testing::check_nlp(*nlp, z, lambda, 0.7, o);
    EXPECT_TRUE(r.ok()) << r.report();
    EXPECT_EQ(r.hessian_checked, std::string(name) != "single_shooting");
  }
}

// --- (a) exact penalty ---------------------------------------------------------------

TEST(SoftPlanners, HighPriceObstacleGivesTheHardPlan) {
  const problems::Scenario hs = slalom(std::nullopt), ss = slalom(core::SoftPenalty{1e4, 0.0});
  const core::Ocp hard = problems::build_planning_ocp(hs), soft = problems::build_planning_ocp(ss);
  ASSERT_TRUE(soft.has_soft_constraints());
  std::vector<Case> runs(std::begin(kIpoptRuns), std::end(kIpoptRuns));
  runs.push_back({"altro", ""});
  // Single shooting from the straight-line guess finds a worse local optimum of the
  // hard problem (cost 589 against 538); both start from the multiple-shooting plan.
  const OcpResult reference = plan(hs, hard, "ipopt", "multiple_shooting");
  ASSERT_TRUE(reference.summary.status.ok());
  for (const Case& run : runs) {
    SCOPED_TRACE(std::string(run.backend) + " " + run.transcription);
    const bool altro = std::string(run.backend) == "altro";
    SolverConfig config;
    config.transcription = run.transcription;
    const bool from_plan = std::string(run.transcription) == "single_shooting";
    const OcpResult h = from_plan ? make_solver(run.backend, config)->solve(hard, reference.trajectory)
                                  : plan(hs, hard, run.backend, run.transcription);
    const OcpResult s = from_plan ? make_solver(run.backend, config)->solve(soft, reference.trajectory)
                                  : plan(ss, soft, run.backend, run.transcription);
    ASSERT_TRUE(h.summary.status.ok()) << h.summary.status.message;
    ASSERT_TRUE(s.summary.status.ok()) << s.summary.status.message;
    // The hard plan touches the barrier (its multiplier is positive), the soft one holds it
    // (altro's AL ends a few millimetres short: its tolerances are looser).
    EXPECT_LT(hard.min_obstacle_clearance(h.trajectory.x), altro ? 1e-2 : 1e-5);
    EXPECT_LE(s.summary.max_slack, 1e-6);
    EXPECT_LE(relative_states(s.trajectory.x, h.trajectory.x), 1e-5);
    EXPECT_NEAR(s.summary.cost, h.summary.cost, 1e-6 * h.summary.cost);
    EXPECT_LE(s.summary.c_max, altro ? 1e-5 : 1e-6);
    std::printf("[ soft    ] %s %s: hard %d iterations %.3f s, soft %d iterations %.3f s, cost %.8g / %.8g\n",
                run.backend, run.transcription, h.summary.iterations, h.summary.solve_time_s, s.summary.iterations,
                s.summary.solve_time_s, h.summary.cost, s.summary.cost);
  }
}

// --- (b) an infeasible hard problem -----------------------------------------------

TEST(SoftPlanners, InfeasibleHardBoundGivesTheLeastViolation) {
  const core::Ocp hard = braking_ocp(std::nullopt);
  const core::SoftPenalty price{1000.0, 10.0};
  const core::Ocp soft = braking_ocp(price);
  const double knot_slacks[] = {0.75, 0.5, 0.25}, mid_slacks[] = {0.875, 0.625, 0.375, 0.125};
  auto price_of = [&](double v) { return price.l1 * v + 0.5 * price.l2 * v * v; };
  double knot_penalty = 0.0, mid_penalty = 0.0;
  for (double v : knot_slacks) knot_penalty += price_of(v);
  for (double v : mid_slacks) mid_penalty += price_of(v);
  std::vector<Case> runs(std::begin(kIpoptRuns), std::end(kIpoptRuns));
  runs.push_back({"altro", ""});
  runs.push_back({"nlopt-slsqp", "single_shooting"});
  runs.push_back({"rti", ""});  // its QPs' soft rows; the summary as the others'
  for (const Case& run : runs) {
    SCOPED_TRACE(std::string(run.backend) + " " + run.transcription);
    SolverConfig config;
    config.transcription = run.transcription;
    const OcpResult h = make_solver(run.backend, config)->solve(hard, hold(hard));
    EXPECT_FALSE(h.summary.status.ok()) << h.summary.status.message;
    const OcpResult r = make_solver(run.backend, config)->solve(soft, hold(soft));
    ASSERT_TRUE(r.summary.status.ok()) << r.summary.status.message;
    const bool collocation = std::string(run.transcription) == "collocation";
    // Full braking until v = 1 (the input bound is hard).
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(r.trajectory.x(1, k), 2.0 - 0.25 * k, 1e-5) << k;
    EXPECT_NEAR(r.trajectory.x(1, 4), 1.0, 1e-5);
    EXPECT_LE(r.trajectory.x.row(1).tail(8).maxCoeff(), 1.0 + 1e-5);
    // The slack reported, c_max over the hard rows only, the cost with the penalty.
    EXPECT_NEAR(r.summary.max_slack, collocation ? 0.875 : 0.75, 1e-5);
    EXPECT_LE(r.summary.c_max, 1e-5);
    const core::Ocp::SoftViolation v = soft.soft_violation(r.trajectory.x, r.trajectory.u);
    EXPECT_NEAR(v.max, 0.75, 1e-5);
    // Four intervals at a = -1; collocation's inputs are continuous, and v_4 = 1 needs
    // a = -1 at knot 4 too, which Simpson's rule charges 1/6 of in interval 4.
    const double inputs = collocation ? 4.0 + 1.0 / 6.0 : 4.0;
    // altro and SLSQP hold the (hard) input bound to about 1e-5: l1 times that per row.
    const bool ipopt = std::string(run.backend) == "ipopt";
    const double tol = ipopt ? 1e-3 : 0.1;
    EXPECT_NEAR(v.penalty, knot_penalty, tol);
    EXPECT_NEAR(r.summary.cost, inputs + knot_penalty + (collocation ? mid_penalty : 0.0), tol);
    std::printf("[ soft    ] %s %s: hard %s after %d iterations; soft %d iterations, cost %.8g, max_slack %.6g\n",
                run.backend, run.transcription, std::string(core::to_string(h.summary.status.code)).c_str(), h.summary.iterations,
                r.summary.iterations, r.summary.cost, r.summary.max_slack);
  }
}

// --- (c) a low price cuts the obstacle ------------------------------------------------

TEST(SoftPlanners, LowPriceCutsTheObstacleAndTheCostIncludesThePenaltyExactly) {
  const core::SoftPenalty price{0.5, 2.0};
  const problems::Scenario ss = slalom(price), hs = slalom(std::nullopt);
  const core::Ocp soft = problems::build_planning_ocp(ss), hard = problems::build_planning_ocp(hs);
  std::vector<Case> runs(std::begin(kIpoptRuns), std::end(kIpoptRuns));
  runs.push_back({"altro", ""});
  for (const Case& run : runs) {
    SCOPED_TRACE(std::string(run.backend) + " " + run.transcription);
    const OcpResult r = plan(ss, soft, run.backend, run.transcription);
    ASSERT_TRUE(r.summary.status.ok()) << r.summary.status.message;
    const OcpResult h = plan(hs, hard, run.backend, run.transcription);
    ASSERT_TRUE(h.summary.status.ok()) << h.summary.status.message;
    const double depth = -soft.min_obstacle_clearance(r.trajectory.x);
    EXPECT_GT(depth, 0.02) << "the plan should pass through the barrier";
    const core::Ocp::SoftViolation v = soft.soft_violation(r.trajectory.x, r.trajectory.u);
    EXPECT_GT(v.max, 0.0);
    EXPECT_NEAR(r.summary.max_slack, v.max, 1e-6 + 1e-4 * v.max);
    EXPECT_LE(r.summary.c_max, 1e-5);
    EXPECT_GT(soft.constraint_violation(r.trajectory.x, r.trajectory.u), 0.0);
    EXPECT_LE(soft.hard_constraint_violation(r.trajectory.x, r.trajectory.u), 1e-5);
    // The cost: the transcription's objective without slacks plus the penalty of the
    // trajectory's violations (collocation's objective is Simpson's, the others' the OCP's).
    double base = soft.cost(r.trajectory.x, r.trajectory.u);
    if (std::string(run.transcription) == "collocation") {
      transcription::HermiteSimpsonNlp inner(soft);
      ASSERT_TRUE(inner.objective(std::span<const double>(r.nlp.z).first(static_cast<std::size_t>(inner.num_variables())),
                                  base));
    }
    EXPECT_NEAR(r.summary.cost, base + v.penalty, 1e-6 * r.summary.cost);
    // Cutting the corner is cheaper than the detour.
    EXPECT_LT(r.summary.cost, h.summary.cost);
    std::printf("[ soft    ] %s %s: %d iterations, depth %.4f m, cost %.8g = %.8g + penalty %.6g (hard %.8g)\n",
                run.backend, run.transcription, r.summary.iterations, depth, r.summary.cost, base, v.penalty,
                h.summary.cost);
  }
}

// --- A start inside the obstacle -------------------------------------------------------

TEST(SoftPlanners, ASoftObstacleMayHoldTheStart) {
  problems::Scenario s = slalom(core::SoftPenalty{100.0, 10.0});
  s.initial_state[0] = 0.9;  // 0.35 m from the post: inside its 0.6 m barrier
  s.initial_state[1] = 0.3;
  const core::Ocp ocp = problems::build_planning_ocp(s);
  ASSERT_LT(ocp.min_obstacle_clearance(ocp.initial_state()), -0.2);
  for (const Case& run : {Case{"ipopt", "multiple_shooting"}, Case{"altro", ""}}) {
    SCOPED_TRACE(run.backend);
    const OcpResult r = plan(s, ocp, run.backend, run.transcription);
    ASSERT_TRUE(r.summary.status.ok()) << r.summary.status.message;
    // The barrier is left, the slack at k = 1 (the start itself is not constrained).
    const core::Ocp::SoftViolation v = ocp.soft_violation(r.trajectory.x, r.trajectory.u);
    EXPECT_GT(v.max, 0.1);
    EXPECT_NEAR(r.summary.max_slack, v.max, 1e-5);
    EXPECT_GE(ocp.min_obstacle_clearance(r.trajectory.x.rightCols(10)), -1e-5);
    EXPECT_NEAR(r.summary.cost, ocp.cost(r.trajectory.x, r.trajectory.u) + v.penalty, 1e-6 * r.summary.cost);
  }
  s.planner.soft_obstacles.reset();
  EXPECT_THROW((void)problems::build_planning_ocp(s), core::ValidationError);
}

// --- (d) planner.soft in scenario files -----------------------------------------------

/// The obstacle scenario's YAML with `entry` inserted at the top of its planner section.
std::string with_planner_entry(const std::string& entry) {
  std::string text = problems::scenario_yaml(problems::load_scenario(problems::resolve_scenario("obstacle")));
  const auto at = text.find("\nplanner:\n");
  EXPECT_NE(at, std::string::npos);
  text.insert(at + 10, "  " + entry + "\n");
  return text;
}

std::string load_error(const std::string& text) {
  try {
    (void)problems::load_scenario_from_string(text, "bad.yaml");
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(SoftPlanners, PlannerSoftReachesThePlanningOcpAndReadsBack) {
  const problems::Scenario hard = problems::load_scenario(problems::resolve_scenario("obstacle"));
  EXPECT_FALSE(hard.planner.soft_obstacles.has_value());
  EXPECT_FALSE(problems::build_planning_ocp(hard).has_soft_constraints());
  const problems::Scenario soft = problems::load_scenario_from_string(
      with_planner_entry("soft: {obstacles: {}, state_bounds: {l1: 50, l2: 0}}"), "soft.yaml");
  ASSERT_TRUE(soft.planner.soft_obstacles.has_value());
  EXPECT_EQ(*soft.planner.soft_obstacles, (core::SoftPenalty{1000.0, 100.0}));  // controller.soft's defaults
  EXPECT_EQ(*soft.planner.soft_state_bounds, (core::SoftPenalty{50.0, 0.0}));
  const problems::Scenario priced = problems::load_scenario_from_string(
      with_planner_entry("soft: {obstacles: {l1: 7000, l2: 3}}"), "priced.yaml");
  EXPECT_EQ(*priced.planner.soft_obstacles, (core::SoftPenalty{7000.0, 3.0}));
  EXPECT_FALSE(priced.planner.soft_state_bounds.has_value());
  const core::Ocp ocp = problems::build_planning_ocp(soft);
  ASSERT_EQ(ocp.path_constraints().size(), 1u);
  EXPECT_EQ(ocp.path_constraints()[0].soft, soft.planner.soft_obstacles);
  EXPECT_EQ(ocp.state_bounds_soft(), soft.planner.soft_state_bounds);
  // The NMPC keeps controller.soft (the shipped scenario's: soft obstacles at the defaults,
  // hard state bounds): planner.soft is the plan's only.
  const core::Ocp nmpc = problems::build_nmpc_ocp(priced);
  ASSERT_EQ(nmpc.path_constraints().size(), 1u);
  EXPECT_EQ(nmpc.path_constraints()[0].soft, hard.controller.soft_obstacles);
  EXPECT_NE(nmpc.path_constraints()[0].soft, priced.planner.soft_obstacles);
  EXPECT_FALSE(problems::build_nmpc_ocp(soft).state_bounds_soft().has_value());
  EXPECT_EQ(problems::build_planning_ocp(priced).path_constraints()[0].soft, priced.planner.soft_obstacles);
  // A planning input: the plan's key follows it.
  EXPECT_NE(problems::planning_yaml(soft), problems::planning_yaml(hard));
  EXPECT_NE(problems::planning_yaml(soft).find("soft:"), std::string::npos);
  const problems::Scenario back = problems::load_scenario_from_string(problems::scenario_yaml(soft), "back.yaml");
  EXPECT_EQ(back.planner.soft_obstacles, soft.planner.soft_obstacles);
  EXPECT_EQ(back.planner.soft_state_bounds, soft.planner.soft_state_bounds);
  EXPECT_EQ(problems::scenario_yaml(back), problems::scenario_yaml(soft));
  EXPECT_EQ(problems::planning_yaml(back), problems::planning_yaml(soft));
}

TEST(SoftPlanners, BadPlannerSoftIsNamed) {
  struct Bad {
    const char* entry;
    const char* message;
  };
  const Bad cases[] = {
      {"soft: {walls: {}}", "planner.soft.walls: unknown constraint family (expected obstacles or state_bounds)"},
      {"soft: {obstacles: {l1: -1}}", "planner.soft.obstacles.l1: must be non-negative (got -1)"},
      {"soft: {state_bounds: {l2: -0.5}}", "planner.soft.state_bounds.l2: must be non-negative (got -0.5)"},
      {"soft: {obstacles: {L1: 5}}", "planner.soft.obstacles.L1: unknown key"},
      {"soft: [1, 2]", "planner.soft: must be a map of constraint families (obstacles, state_bounds)"},
      {"soft: {obstacles: {l1: .nan}}", "planner.soft.obstacles.l1: "},
  };
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.entry);
    const std::string message = load_error(with_planner_entry(c.entry));
    EXPECT_NE(message.find(c.message), std::string::npos) << message;
    EXPECT_EQ(message.rfind("bad.yaml:", 0), 0u) << message;
  }
}

TEST(SoftPlanners, SoftStateBoundsInThePlanAdmitAStartOutsideThem) {
  const std::string outside = problems::scenario_yaml(problems::load_scenario(problems::resolve_scenario("obstacle")));
  std::string text = outside;
  const auto at = text.find("v: [0, 0, 0]");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 12, "v: [0, 0.6, 0]");  // above the 0.4 m/s bound
  EXPECT_NE(load_error(text).find("initial.v: component vy = 0.6 is outside the bounds"), std::string::npos)
      << load_error(text);
  const auto planner = text.find("\nplanner:\n");
  text.insert(planner + 10, "  soft: {state_bounds: {l1: 100}}\n");
  EXPECT_EQ(load_error(text), "(loaded)");
}

}  // namespace
}  // namespace ocplab::backends
