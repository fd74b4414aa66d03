// Any model family flies: the generic CVODE plant of a family's own dynamics
// (sim::ModelPlant) and the generic flight of control/, on the planar air-bearing
// family: the plant against RK4, its limits, bias and errors; the planar slalom
// flown end to end on its Ipopt plan with the state addressed by group names.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "backends/solver.hpp"
#include "control/experiment.hpp"
#include "control/flight.hpp"
#include "control/montecarlo.hpp"
#include "control/tracking.hpp"
#include "core/validation.hpp"
#include "integrators/rk4.hpp"
#include "problems/scenario.hpp"
#include "sim/model_plant.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

Scenario slalom() { return problems::load_scenario(problems::resolve_scenario("planar_slalom")); }

backends::OcpResult ipopt_plan(const Scenario& s) {
  const core::Ocp ocp = problems::build_planning_ocp(s);
  backends::SolverConfig config;
  config.transcription = s.planner.transcription;
  config.options = s.planner.options;
  auto solver = backends::make_solver(s.planner.backend, config);
  return solver->solve(ocp, problems::initial_guess(s, ocp));
}

TEST(ModelPlant, MatchesAFineRk4OfTheSameDynamics) {
  const Scenario s = slalom();
  Eigen::VectorXd x0 = s.initial_state;
  x0[2] = 0.3;  // yaw
  x0[4] = 0.05;  // vy
  sim::ModelPlant plant(s.model.model, s.model.parameters, x0);
  Eigen::VectorXd u = Eigen::VectorXd::Zero(s.model.model->nu());
  u[0] = 0.3;
  u[3] = 0.2;
  plant.apply(sim::ModelPlant::kPoint, std::span<const double>(u.data(), static_cast<std::size_t>(u.size())));
  ASSERT_TRUE(plant.advance(1.0).ok());
  integrators::Rk4 rk4(*s.model.model);
  Eigen::VectorXd x = x0;
  Eigen::VectorXd next(x.size());
  for (int k = 0; k < 1000; ++k) {
    rk4.step(x, u, s.model.parameters, 1e-3, next);
    x = next;
  }
  EXPECT_NEAR(plant.time(), 1.0, 1e-15);
  EXPECT_LT((plant.measure(sim::ModelPlant::kPoint, true) - x).lpNorm<Eigen::Infinity>(), 1e-7);
  EXPECT_EQ(plant.counters().advances, 1);
  EXPECT_GE(plant.counters().restarts, 1);
}

TEST(ModelPlant, ClampsToTheActuatorLimitsAfterTheBias) {
  const Scenario s = slalom();
  sim::ModelPlantOptions o;
  o.input_lower = s.bounds.input_lower;
  o.input_upper = s.bounds.input_upper;
  sim::ModelPlant plant(s.model.model, s.model.parameters, s.initial_state, o);
  const int nu = s.model.model->nu();
  Eigen::VectorXd u = Eigen::VectorXd::Constant(nu, 2.0);
  u[1] = -1.0;
  u[2] = 0.25;
  plant.set_input_bias(Eigen::VectorXd::Constant(nu, 0.1));
  plant.apply("system", std::span<const double>(u.data(), static_cast<std::size_t>(nu)));
  EXPECT_DOUBLE_EQ(plant.input()[0], 0.5);   // 2.1 clamped to the upper bound 0.5
  EXPECT_DOUBLE_EQ(plant.input()[1], 0.0);   // -0.9 clamped to the lower bound 0
  EXPECT_DOUBLE_EQ(plant.input()[2], 0.35);  // 0.25 + 0.1
}

TEST(ModelPlant, BadInputNamesTheField) {
  const Scenario s = slalom();
  sim::ModelPlant plant(s.model.model, s.model.parameters, s.initial_state);
  const auto field = [](auto&& f) {
    try {
      f();
    } catch (const core::ValidationError& e) {
      return e.field();
    }
    return std::string("(no error)");
  };
  EXPECT_EQ(field([&] { (void)plant.measure("cobot1", true); }), "point");
  EXPECT_EQ(field([&] { plant.apply("system", std::vector<double>{1.0}); }), "commands");
  EXPECT_EQ(field([&] { plant.advance(-1.0); }), "dt");
  EXPECT_EQ(field([&] { plant.set_input_bias(Eigen::VectorXd::Zero(2)); }), "input_bias");
  Eigen::VectorXd bad = s.initial_state;
  bad[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field([&] { sim::ModelPlant(s.model.model, s.model.parameters, bad); }), "x0[3]");
  EXPECT_EQ(field([&] { sim::ModelPlant(s.model.model, {1.0}, s.initial_state); }), "parameters");
}

TEST(TrackingErrors, LabelsAndErrorsComeFromTheStateGroups) {
  const Scenario s = slalom();
  const TrackingErrors e(*s.model.model);
  EXPECT_EQ(e.labels(), (std::vector<std::string>{"p", "att", "v", "yaw_rate"}));
  Eigen::VectorXd x = s.initial_state, ref = s.initial_state;
  x.head<2>() << 0.3, 0.4;
  x[2] = std::numbers::pi - 0.1;  // yaw
  ref[2] = -std::numbers::pi + 0.1;  // 0.2 rad away across the wrap
  Eigen::VectorXd out(e.size());
  e.evaluate(x, ref, out);
  EXPECT_NEAR(out[0], 0.5, 1e-15);
  EXPECT_NEAR(out[1], 0.2, 1e-12);
  EXPECT_EQ(out[2], 0.0);
}

TEST(ModelFlight, PlanarSlalomFliesItsPlanAroundThePost) {
  const Scenario s = slalom();
  const ExperimentResult r = run_experiment(s, ipopt_plan);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_EQ(r.phases.size(), 1u);
  EXPECT_EQ(r.phases[0].plan_status, "success");
  EXPECT_EQ(r.summary.steps, 200);  // the 20 s plan at ts = 0.1 s
  EXPECT_EQ(r.summary.error_labels, (std::vector<std::string>{"p", "att", "v", "yaw_rate"}));
  EXPECT_EQ(r.summary.non_optimal_steps, 0);
  // It tracks the plan (the plant is the prediction model: only the RTI's one
  // iteration per tick separates them) and keeps out of the post's barrier.
  EXPECT_LT(r.summary.error("p").max, 0.02);
  EXPECT_LT(r.summary.error("att").max, 0.05);
  EXPECT_GT(r.summary.min_obstacle_clearance_m, -1e-3);
  EXPECT_TRUE(std::isfinite(r.summary.min_obstacle_clearance_m));
  const Eigen::VectorXd& last = r.records.back().x;
  EXPECT_NEAR(last[0], 2.0, 0.05);
  EXPECT_NEAR(last[1], 1.0, 0.05);
  EXPECT_GT(r.plant.advances, 0);
  for (const LoopRecord& rec : r.records) {
    ASSERT_TRUE(rec.u.allFinite());
    ASSERT_EQ(rec.errors.size(), 4);
    EXPECT_GE(rec.u.minCoeff(), -1e-9);  // push-only thrusters
  }
}

TEST(ModelFlight, PerturbedRunsDrawOnTheModelsTangentSpace) {
  const Scenario s = slalom();
  const Perturbation p = draw_perturbation(s, 7, 3, 0.025, 1.0);
  EXPECT_EQ(p.initial_error.size(), s.model.model->ndx());
  EXPECT_EQ(p.input_bias.size(), s.model.model->nu());
  ASSERT_EQ(p.faults.size(), 1u);
  if (p.faults[0].kind == Fault::Kind::rotor_stuck) {
    EXPECT_EQ(p.faults[0].vehicle, "system");
    EXPECT_LT(p.faults[0].rotor, s.model.model->nu());
  }
  const Eigen::VectorXd x = perturbed_state(*s.model.model, s.initial_state, p.initial_error);
  EXPECT_NEAR((x - s.initial_state).norm(), p.initial_error.norm(), 1e-12);  // no quaternions: additive
}

TEST(ModelFlight, WhatTheGenericPlantCannotFlyIsRejectedWithTheField) {
  Scenario s = slalom();
  s.simulation.then = "formation_transport";
  try {
    (void)run_experiment(s, ipopt_plan);
    FAIL() << "expected a ValidationError";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.then"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ocplab::control
