// Assemblies written out in scenario files fly as their case, for n vehicles: the
// three-vehicle transport with three distributed NMPCs (each on the joint 18-input
// model, applying its own 6) or one central NMPC, the three-vehicle approach with
// its grasp, and (optimized builds) the shipped three_vehicle_transport planned by
// Ipopt and ALTRO to the same optimum and flown from the plan.
#include <gtest/gtest.h>

#include <cmath>

#include "backends/solver.hpp"
#include "control/experiment.hpp"
#include "control/plan_output.hpp"
#include "problems/freeflyer/assembly_spec.hpp"
#include "problems/scenario.hpp"
#include "tests/support/flight_scenarios.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

using testing::hold_plan;
using testing::setpoint_run;
using testing::shipped;

TEST(AssemblyFlight, ThreeDistributedControllersShareTheJointModel) {
  const ExperimentResult r = run_experiment(setpoint_run(shipped("three_vehicle_transport"), 3.0), {});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_EQ(r.phases.size(), 1u);
  EXPECT_EQ(r.phases[0].controllers, (std::vector<std::string>{"cobot1", "cobot2", "cobot3"}));
  ASSERT_EQ(r.records.size(), 30u * 3u);
  for (std::size_t k = 0; k + 2 < r.records.size(); k += 3) {
    // All three measure the one rigid cluster; each applies its own 6 of the 18 inputs.
    EXPECT_EQ((r.records[k].x - r.records[k + 1].x).norm(), 0.0);
    EXPECT_EQ((r.records[k].x - r.records[k + 2].x).norm(), 0.0);
    for (std::size_t c = 0; c < 3; ++c) EXPECT_EQ(r.records[k + c].u.size(), 6);
  }
  EXPECT_EQ(r.summary.non_optimal_steps, 0);
  EXPECT_LT(r.records.back().e_p, 0.05);
}

TEST(AssemblyFlight, ACentralControllerDrivesAllThreeVehicles) {
  Scenario s = setpoint_run(shipped("three_vehicle_transport"), 3.0);
  s.controller.formation = "central";
  const ExperimentResult r = run_experiment(s, {});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_EQ(r.phases[0].controllers.size(), 1u);
  ASSERT_EQ(r.records.size(), 30u);
  EXPECT_EQ(r.records.front().u.size(), 18);
  EXPECT_LT(r.records.back().e_p, 0.05);
}

/// The three vehicles of three_vehicle_transport without the payload, approaching
/// the pickup pose; then the grasp and the transport.
const std::string kApproach = R"(name: three_vehicle_approach
model:
  family: freeflyer
  assembly:
    vehicles:
      - {name: cobot1, position: [0, -0.4, 0]}
      - {name: cobot2, position: [0, 0.4, 0]}
      - {name: cobot3, position: [0.6928203230275509, 0, 0]}
  clearance_radius: 1.0
horizon: {knots: 21, dt: 0.1}
initial: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
goal: {p: [0, 0, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}
cost:
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}
controller:
  N: 20
  ts: 0.1
  W_p: 20
  W_theta: 20
  W_u: 1
  W_pN: 20
  W_thetaN: 20
  bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}
simulation:
  reference: plan
  delay: measured
  then: three_vehicle_transport
  grasp: {tolerance_p: 0.05, tolerance_v: 0.05, timeout: 30}
)";

TEST(AssemblyFlight, ThreeVehiclesApproachGraspAndTransport) {
  // The approach holds the pickup pose for 2 s; the cuboid waits there, is grasped by
  // all three, and the transport flies the 18-input model with three NMPCs.
  const Scenario s = problems::load_scenario_from_string(kApproach, "three_vehicle_approach.yaml");
  EXPECT_EQ(s.model.properties["configuration"], "pair");  // vehicles only: each flies free
  const ExperimentResult r = run_experiment(s, [](const Scenario& sc) { return hold_plan(sc, 2.0); });
  testing::expect_grasp_and_transport(r, 3, "three_vehicle_transport", 2.0);
  if (::testing::Test::HasFatalFailure()) return;
  // Before the grasp each vehicle measures its own CoM (6 inputs); after it all measure the cluster (18-input model).
  std::size_t before = 0, after = 0;
  for (std::size_t k = 0; k < r.records.size(); ++k) {
    ASSERT_TRUE(r.records[k].x.allFinite());
    EXPECT_EQ(r.records[k].u.size(), 6);
    if (r.record_phase[k] == 0) {
      ++before;
      EXPECT_GT((r.records[k].x.head<3>() - s.initial_state.head<3>()).norm(), 0.4);
    } else {
      ++after;
    }
  }
  EXPECT_GT(before, 0u);
  EXPECT_GT(after, 0u);
  EXPECT_LT(r.records.back().e_p, 0.1);
}

TEST(AssemblyFlight, TheTransportMustHoldTheApproachsVehicles) {
  std::string text = kApproach;
  text.replace(text.find("[0.6928203230275509, 0, 0]"), 26, "[0.7, 0, 0]");
  const Scenario s = problems::load_scenario_from_string(text, "moved.yaml");
  try {
    (void)run_experiment(s, [](const Scenario& sc) { return hold_plan(sc, 1.0); });
    ADD_FAILURE() << "ran";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.then"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("same names, order, relative positions and orientations"), std::string::npos)
        << e.what();
  }
  text = kApproach;
  text.replace(text.find("[0.6928203230275509, 0, 0]}"), 27, "[0.6928203230275509, 0, 0], orientation: [0, 0, 0, 1]}");
  const Scenario turned = problems::load_scenario_from_string(text, "turned.yaml");
  EXPECT_THROW((void)run_experiment(turned, [](const Scenario& sc) { return hold_plan(sc, 1.0); }), core::ValidationError);
}

TEST(AssemblyFlight, AnAssemblyFliesOnItsOwnBodiesOnly) {
  Scenario s = shipped("three_vehicle_transport");
  s.simulation.plant_configuration = "formation";
  try {
    (void)run_experiment(s, [](const Scenario& sc) { return hold_plan(sc, 1.0); });
    ADD_FAILURE() << "ran";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.plant.configuration"), std::string::npos) << e.what();
  }
}

/// Plans `s` with its planner (Ipopt) and with ALTRO from the scenario's guess: both
/// succeed, meet every constraint to 1e-5, clear the obstacle, and agree within 1 %.
backends::OcpResult plan_with_both_backends(const Scenario& s) {
  const core::Ocp ocp = problems::build_planning_ocp(s);
  const core::Trajectory guess = problems::initial_guess(s, ocp);
  auto plan_with = [&](const std::string& backend) {
    return backends::make_solver(backend, planner_config(s, backend, ""))->solve(ocp, guess);
  };
  const backends::OcpResult ipopt = plan_with(s.planner.backend);
  const backends::OcpResult altro = plan_with("altro");
  for (const backends::OcpResult* r : {&ipopt, &altro}) {
    EXPECT_TRUE(r->summary.status.ok()) << r->summary.status.message;
    EXPECT_LE(ocp.constraint_violation(r->trajectory.x, r->trajectory.u), 1e-5);
    EXPECT_GE(ocp.min_obstacle_clearance(r->trajectory.x), -1e-5);
  }
  EXPECT_LE(std::abs(altro.summary.cost - ipopt.summary.cost), 0.01 * ipopt.summary.cost)
      << "ipopt " << ipopt.summary.cost << ", altro " << altro.summary.cost;
  return ipopt;
}

// The shipped problem on a coarse grid (101 knots at 1 s: the same 100 s), in every
// build: a few seconds optimized.
TEST(AssemblyFlight, ThreeVehicleTransportOnACoarseGridPlansAlikeWithIpoptAndAltro) {
  Scenario s = shipped("three_vehicle_transport");
  s.knots = 101;
  s.dt = 1.0;
  (void)plan_with_both_backends(s);
}

// The shipped scenario at its full size (1001 knots, 18 inputs): Ipopt (the
// scenario's planner: Gauss-Newton Hessian) and ALTRO reach the same optimum
// within 1 %, both meet every constraint, and the three distributed NMPCs fly
// Ipopt's plan with success and non-negative clearance.  Optimized builds only
// (Ipopt takes about a minute even optimized).
TEST(AssemblyFlight, ThreeVehicleTransportPlansWithIpoptAndAltroAndFlies) {
#ifndef NDEBUG
  GTEST_SKIP() << "optimized builds only (NDEBUG): 1001 knots with 18 inputs take minutes without optimization";
#endif
  const Scenario s = shipped("three_vehicle_transport");
  ASSERT_EQ(s.knots, 1001);
  const backends::OcpResult ipopt = plan_with_both_backends(s);
  ASSERT_TRUE(ipopt.summary.status.ok());
  const ExperimentResult run = run_experiment(s, [&](const Scenario&) { return ipopt; });
  ASSERT_TRUE(run.status.ok()) << run.status.message;
  EXPECT_EQ(run.phases[0].controllers.size(), 3u);
  EXPECT_GE(run.summary.min_obstacle_clearance_m, 0.0);
  EXPECT_LT(run.summary.error("p").max, 0.01);
  EXPECT_EQ(run.summary.non_optimal_steps, 0);
}

}  // namespace
}  // namespace ocplab::control
