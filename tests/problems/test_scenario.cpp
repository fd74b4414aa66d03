// Scenario files: every shipped thesis problem loads and builds a valid OCP of
// the encoded size; malformed files are rejected with file:line and the field path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::problems {
namespace {

struct Expected {
  std::string name;
  int nu;
  int obstacles;
  std::vector<std::string> bounded;  // bounds groups in file order
  double q_weight;                   // Q_Theta
  Eigen::Vector3d start, goal;
  double w_p;  // controller W_p
};

const std::vector<std::string> kThesisBounds = {"u", "v", "w", "p"};

const std::vector<Expected> kShipped = {
    {"step_unconstrained", 6, 0, {}, 400, {0, 0, 5}, {0, 5, 5}, 20},
    {"step", 6, 0, kThesisBounds, 400, {0, 0, 5}, {0, 5, 5}, 20},
    {"step_payload", 6, 0, kThesisBounds, 400, {0, 0, 5}, {0, 5, 5}, 50},
    {"obstacle", 6, 1, kThesisBounds, 400, {0, 0, 5}, {0, 10, 5}, 20},
    {"obstacle_payload", 6, 1, kThesisBounds, 800, {0, 0, 5}, {0, 10, 5}, 20},
    {"two_obstacles", 6, 2, kThesisBounds, 1000, {0, 0, 5}, {0, 12, 5}, 200},
    {"formation_approach", 12, 1, kThesisBounds, 400, {0, 0, 5}, {0, 8, 5}, 20},
    {"formation_transport", 12, 1, kThesisBounds, 2000, {0, 8, 5}, {0, 0, 5}, 500},
};

double weight_of(const std::vector<core::ResidualSegment>& segments, const std::string& group) {
  for (const core::ResidualSegment& s : segments) {
    if (s.group == group) return s.weight;
  }
  return -1.0;
}

TEST(Scenario, ShippedListIsTheThesisFilesAndTheClosedLoopExperiments) {
  std::vector<std::string> names;
  for (const Expected& e : kShipped) names.push_back(e.name);
  // Experiments whose offline problem repeats one above (docs/experiments.md).
  for (const char* n : {"waypoint_step", "unmodelled_payload", "formation_payload"}) names.push_back(n);
  // Beyond the thesis: planned in flight, a moving obstacle (issue 17).
  for (const char* n : {"online_obstacle", "crossing_obstacle", "appearing_obstacle"}) names.push_back(n);
  // Beyond the thesis: an assembly written out in the file (issue 17).
  for (const char* n : {"three_vehicle_payload", "three_vehicle_transport"}) names.push_back(n);
  // The large-rotation experiments (setpoint re-orientations, docs/attitude.md).
  for (const char* n : {"yaw170", "roll90"}) names.push_back(n);
  // The minimum-time versions of step and obstacle (horizon.free_time).
  for (const char* n : {"step_min_time", "obstacle_min_time"}) names.push_back(n);
  // Other families' scenarios (problems/models/scenarios/).
  names.push_back("planar_slalom");
  for (const char* n : {"cartpole_swingup", "car_parallel_park", "quadrotor_obstacles", "chain_of_masses"}) {
    names.push_back(n);
  }
  std::sort(names.begin(), names.end());
  EXPECT_EQ(shipped_scenarios(), names);
}

TEST(Scenario, ClosedLoopExperimentsSayHowTheyFly) {
  const Scenario w = load_scenario(resolve_scenario("waypoint_step"));
  EXPECT_EQ(w.simulation.reference, Scenario::Simulation::Reference::setpoint);
  ASSERT_EQ(w.simulation.waypoints.size(), 1u);
  EXPECT_EQ(w.simulation.waypoints[0].state.head<3>(), Eigen::Vector3d(0, 1, 5));
  EXPECT_DOUBLE_EQ(w.controller.W_thetaN, 10000.0);
  const Scenario u = load_scenario(resolve_scenario("unmodelled_payload"));
  EXPECT_EQ(u.model.properties["configuration"], "single");
  EXPECT_EQ(u.simulation.plant_configuration, "payload");
  const Scenario f = load_scenario(resolve_scenario("formation_payload"));
  EXPECT_EQ(f.simulation.then, "formation_transport");
  EXPECT_DOUBLE_EQ(f.simulation.grasp_tolerance_p, 0.05);
  // Every experiment keeps only the motors' limit in its NMPC (Sec. 6.3.1), obstacles on.
  for (const std::string& name : shipped_scenarios()) {
    if (name == "step_unconstrained") continue;
    SCOPED_TRACE(name);
    const Scenario s = load_scenario(resolve_scenario(name));
    if (s.model_family != "freeflyer") continue;
    EXPECT_TRUE(s.controller.bounds.state_upper.array().isInf().all());
    EXPECT_NEAR(s.controller.bounds.input_upper.maxCoeff(), 0.94284, 1e-4);  // 10000 rpm in N
    EXPECT_TRUE(s.controller.obstacles);
    EXPECT_EQ(s.simulation.delay, Scenario::Simulation::Delay::measured);
  }
}

TEST(Scenario, ResolvedYamlReadsBackToTheSameScenario) {
  for (const std::string& name : shipped_scenarios()) {
    SCOPED_TRACE(name);
    const Scenario a = load_scenario(resolve_scenario(name));
    const Scenario b = load_scenario_from_string(scenario_yaml(a), name + ".yaml");
    EXPECT_EQ(b.name, a.name);
    EXPECT_EQ(b.knots, a.knots);
    EXPECT_EQ(b.dt, a.dt);
    EXPECT_EQ(b.initial_state, a.initial_state);
    EXPECT_EQ(b.goal_mask, a.goal_mask);
    EXPECT_EQ(b.goal_state, a.goal_state);
    EXPECT_EQ(b.cost.reference, a.cost.reference);
    ASSERT_EQ(b.cost.stage.size(), a.cost.stage.size());
    for (std::size_t i = 0; i < a.cost.stage.size(); ++i) EXPECT_EQ(b.cost.stage[i].weight, a.cost.stage[i].weight);
    ASSERT_EQ(b.cost.terminal.size(), a.cost.terminal.size());
    for (std::size_t i = 0; i < a.cost.terminal.size(); ++i) {
      EXPECT_EQ(b.cost.terminal[i].weight, a.cost.terminal[i].weight);
    }
    EXPECT_EQ(b.bounds.state_lower, a.bounds.state_lower);
    EXPECT_EQ(b.bounds.state_upper, a.bounds.state_upper);
    EXPECT_EQ(b.bounds.input_lower, a.bounds.input_lower);
    EXPECT_EQ(b.bounds.input_upper, a.bounds.input_upper);
    EXPECT_EQ(b.controller.bounds.input_upper, a.controller.bounds.input_upper);
    EXPECT_EQ(b.controller.bounds.state_upper, a.controller.bounds.state_upper);
    ASSERT_EQ(b.obstacles.size(), a.obstacles.size());
    for (std::size_t i = 0; i < a.obstacles.size(); ++i) {
      EXPECT_EQ(b.obstacles[i].center, a.obstacles[i].center);
      EXPECT_EQ(b.obstacles[i].barrier_radius(), a.obstacles[i].barrier_radius());
    }
    EXPECT_EQ(b.controller.W_p, a.controller.W_p);
    EXPECT_EQ(b.controller.W_u, a.controller.W_u);
    EXPECT_EQ(b.controller.obstacle_backoff, a.controller.obstacle_backoff);
    EXPECT_EQ(b.model.parameters, a.model.parameters);
    EXPECT_EQ(b.simulation.reference, a.simulation.reference);
    EXPECT_EQ(b.simulation.waypoints.size(), a.simulation.waypoints.size());
    EXPECT_EQ(b.simulation.plant_configuration, a.simulation.plant_configuration);
    EXPECT_EQ(b.simulation.then, a.simulation.then);
    // And once more: the text is a fixed point.
    EXPECT_EQ(scenario_yaml(b), scenario_yaml(a));
  }
}

TEST(Scenario, EveryShippedScenarioLoadsAndBuildsItsOcp) {
  for (const Expected& e : kShipped) {
    SCOPED_TRACE(e.name);
    const Scenario s = load_scenario(resolve_scenario(e.name));
    EXPECT_EQ(s.name, e.name);
    EXPECT_EQ(s.knots, 1001);
    EXPECT_DOUBLE_EQ(s.dt, 0.1);
    EXPECT_EQ(s.bounds.groups, e.bounded);
    EXPECT_EQ(static_cast<int>(s.obstacles.size()), e.obstacles);
    EXPECT_DOUBLE_EQ(weight_of(s.cost.stage, "p"), 10.0);
    EXPECT_DOUBLE_EQ(weight_of(s.cost.stage, "q"), e.q_weight);
    EXPECT_DOUBLE_EQ(weight_of(s.cost.stage, "u"), 100.0);
    EXPECT_DOUBLE_EQ(weight_of(s.cost.terminal, "q"), 10.0 * e.q_weight);
    EXPECT_EQ(weight_of(s.cost.terminal, "u"), -1.0);
    EXPECT_EQ(s.controller.N, 20);
    EXPECT_DOUBLE_EQ(s.controller.ts, 0.1);
    EXPECT_DOUBLE_EQ(s.controller.W_p, e.w_p);
    EXPECT_EQ(s.planner.backend, "ipopt");

    const core::Ocp ocp = build_planning_ocp(s);
    EXPECT_EQ(ocp.horizon(), 1000);
    EXPECT_EQ(ocp.nx(), 13);
    EXPECT_EQ(ocp.nu(), e.nu);
    EXPECT_EQ(static_cast<int>(ocp.obstacles().size()), e.obstacles);
    EXPECT_EQ(ocp.stage_costs().size(), 1u);
    EXPECT_EQ(ocp.terminal_costs().size(), 1u);
    EXPECT_TRUE((ocp.initial_state().head<3>() - e.start).isZero());
    ASSERT_TRUE(ocp.has_goal());
    EXPECT_TRUE((ocp.goal().head<3>() - e.goal).isZero());
    EXPECT_TRUE((ocp.state_reference(500).head<3>() - e.goal).isZero());
    int finite_state_bounds = 0;
    for (int i = 0; i < ocp.nx(); ++i) finite_state_bounds += std::isfinite(ocp.state_upper()[i]) ? 1 : 0;
    EXPECT_EQ(finite_state_bounds, e.bounded.empty() ? 0 : 9);  // p, v, w; never q
    for (const core::SphereObstacle& o : ocp.obstacles()) {
      EXPECT_DOUBLE_EQ(o.radius, 1.0);
      EXPECT_DOUBLE_EQ(o.margin, 0.5);
      EXPECT_DOUBLE_EQ(o.clearance, e.nu == 12 ? 1.0 : 0.5);
    }
    // The guess is deterministic, starts at x0, ends at the goal and stays out of every barrier.
    const core::Trajectory guess = initial_guess(s, ocp);
    ASSERT_EQ(guess.x.cols(), 1001);
    EXPECT_EQ(guess.u.cols(), 1000);
    EXPECT_TRUE(guess.u.isZero());
    EXPECT_NEAR(guess.t.back(), 100.0, 1e-9);
    EXPECT_TRUE(guess.x.col(0).isApprox(ocp.initial_state()));
    EXPECT_TRUE((guess.x.col(1000).head<3>() - e.goal).isZero(1e-12));
    EXPECT_GE(ocp.min_obstacle_clearance(guess.x), -1e-9);
  }
}

TEST(Scenario, BoundsFollowTheThesis) {
  const core::Ocp step = build_planning_ocp(load_scenario(resolve_scenario("step")));
  // eq. 6.2: 4000 rpm -> lambda_rpm 4000^2 = 0.15085 N.
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(step.input_upper()[i], 0.15085, 1e-5);
    EXPECT_NEAR(step.input_lower()[i], -0.15085, 1e-5);
  }
  EXPECT_EQ(step.state_lower().head<3>(), Eigen::Vector3d(-2, -1, 3));
  EXPECT_EQ(step.state_upper().head<3>(), Eigen::Vector3d(2, 15, 7));
  EXPECT_EQ(step.state_upper().segment<3>(3), Eigen::Vector3d::Constant(0.4));
  EXPECT_EQ(step.state_lower().segment<3>(10), Eigen::Vector3d::Constant(-0.3));
  EXPECT_TRUE(std::isinf(step.state_upper()[6]));

  const core::Ocp approach = build_planning_ocp(load_scenario(resolve_scenario("formation_approach")));
  EXPECT_EQ(approach.state_lower().head<3>(), Eigen::Vector3d(0, -1, 4));  // eqs. 6.17, 6.14, 6.16
  EXPECT_EQ(approach.state_upper().head<3>(), Eigen::Vector3d(4, 15, 7));
  EXPECT_NEAR(approach.input_upper()[11], 0.15085, 1e-5);
  const core::Ocp transport = build_planning_ocp(load_scenario(resolve_scenario("formation_transport")));
  EXPECT_EQ(transport.state_lower().head<3>(), Eigen::Vector3d(-4, -1, 3));  // eqs. 6.19, 6.14, 6.18
  EXPECT_EQ(transport.state_upper().head<3>(), Eigen::Vector3d(0, 15, 7));
}

TEST(Scenario, GuessDetoursTowardsTheFreeSide) {
  // The straight line of the approach passes through the obstacle's center; the
  // guess goes round on +x (the only side the bounds allow), the transport on -x.
  struct Case {
    std::string name;
    double side;
    int knot_at_y5;  // y = 5 lies 5/8 of the way (approach) or 3/8 (transport)
  };
  for (const Case& c : {Case{"formation_approach", 1.0, 625}, Case{"formation_transport", -1.0, 375}}) {
    SCOPED_TRACE(c.name);
    const Scenario s = load_scenario(resolve_scenario(c.name));
    const core::Ocp ocp = build_planning_ocp(s);
    const core::Trajectory g = initial_guess(s, ocp);
    EXPECT_NEAR(g.x(1, c.knot_at_y5), 5.0, 1e-12);
    EXPECT_NEAR(c.side * g.x(0, c.knot_at_y5), 2.5, 1e-9);  // on the barrier: 1 + 0.5 + 1
    EXPECT_LE(ocp.constraint_violation(g.x, g.u), 1e-9);    // bounds, goal and obstacles hold
    EXPECT_TRUE(g.x.isApprox(initial_guess(s, ocp).x));     // deterministic
  }
}

const std::string kBase = R"(name: base
model:
  family: freeflyer
  configuration: single
horizon: {knots: 11, dt: 0.1}
initial: {p: [0, 0, 5], q: [1, 0, 0, 0]}
goal: {p: [0, 5, 5], v: [0, 0, 0]}
cost:
  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}
bounds:
  u: {lower: -4000, upper: 4000, unit: rpm}
  p: {lower: [-2, -1, 3], upper: [2, 15, 7]}
obstacles:
  - {center: [0, 2.5, 5], radius: 0.2}
)";

/// kBase with `from` replaced by `to` (which must occur).
std::string edited(const std::string& from, const std::string& to) {
  std::string s = kBase;
  const auto at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

std::string load_error(const std::string& yaml) {
  try {
    (void)load_scenario_from_string(yaml, "bad.yaml");
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "(loaded)";
}

TEST(Scenario, BaseLoadsWithDefaults) {
  const Scenario s = load_scenario_from_string(kBase, "base.yaml");
  EXPECT_EQ(s.file, "");
  EXPECT_EQ(s.knots, 11);
  // Goal mask: exactly p and v.
  std::vector<bool> mask(13, false);
  for (int i = 0; i < 6; ++i) mask[static_cast<std::size_t>(i)] = true;
  EXPECT_EQ(s.goal_mask, mask);
  // Initial groups not given are zero; the reference is the goal where given, else zero / identity.
  EXPECT_TRUE(s.initial_state.segment<3>(3).isZero());
  EXPECT_EQ(s.cost.reference.head<3>(), Eigen::Vector3d(0, 5, 5));
  EXPECT_EQ(s.cost.reference[6], 1.0);
  EXPECT_EQ(s.cost.attitude, core::AttitudeResidual::raw);
  EXPECT_DOUBLE_EQ(weight_of(s.cost.terminal, "w"), 4000.0);
  EXPECT_DOUBLE_EQ(s.obstacles[0].margin, 0.5);     // thesis default
  EXPECT_DOUBLE_EQ(s.obstacles[0].clearance, 0.5);  // the family's r_clear of a single vehicle
  EXPECT_EQ(s.controller.N, 20);
  EXPECT_DOUBLE_EQ(s.controller.W_thetaN, 20.0);
  EXPECT_EQ(s.controller.attitude_error, core::AttitudeResidual::dtheta);
  EXPECT_EQ(s.planner.transcription, "multiple_shooting");
  EXPECT_TRUE(std::isinf(s.bounds.state_upper[3]));
}

TEST(Scenario, OptionalSectionsAreRead) {
  const Scenario s = load_scenario_from_string(
      kBase +
          "controller: {N: 40, ts: 0.05, W_p: 7}\n"
          "planner: {backend: altro, transcription: collocation, options: {max_iter: 50, mu_strategy: adaptive}}\n",
      "opt.yaml");
  EXPECT_EQ(s.controller.N, 40);
  EXPECT_DOUBLE_EQ(s.controller.W_pN, 7.0);  // defaults to W_p
  for (const auto& [name, a] : {std::pair{"psi", core::AttitudeResidual::psi}, std::pair{"e_R", core::AttitudeResidual::e_R},
                                std::pair{"log", core::AttitudeResidual::log}}) {
    const Scenario e = load_scenario_from_string(kBase + "controller: {attitude_error: " + name + "}\n", "att.yaml");
    EXPECT_EQ(e.controller.attitude_error, a);
    // The NMPC's stage residual: 3 (p) + 3 (the attitude residual) + nu rows, with that residual.
    EXPECT_EQ(build_nmpc_ocp(e).stage_costs()[0].residual->size(), 3 + 3 + 6);
    EXPECT_EQ(load_scenario_from_string(scenario_yaml(e), "again.yaml").controller.attitude_error, a);
  }
  EXPECT_EQ(s.planner.backend, "altro");
  ASSERT_EQ(s.planner.options.size(), 2u);
  EXPECT_EQ(s.planner.options[0], std::make_pair(std::string("max_iter"), std::string("50")));
  const Scenario n = load_scenario_from_string(
      edited("  weights:", "  type: nmpc\n  terminal_weights: {p: 3}\n  weights:"), "nmpc.yaml");
  EXPECT_EQ(n.cost.attitude, core::AttitudeResidual::dtheta);
  ASSERT_EQ(n.cost.terminal.size(), 1u);
  EXPECT_DOUBLE_EQ(n.cost.terminal[0].weight, 3.0);
  EXPECT_EQ(build_planning_ocp(n).stage_costs()[0].residual->size(), 3 + 3 + 3 + 3 + 6);
}

TEST(Scenario, OtherFamiliesUseTheirOwnGroups) {
  const std::vector<std::string> families = model_family_names();
  if (std::find(families.begin(), families.end(), "planar") == families.end()) GTEST_SKIP() << "no planar family";
  const Scenario s = load_scenario_from_string(R"(model: {family: planar}
horizon: {knots: 21, dt: 0.5}
initial: {p: [0, 0], yaw: 3.0}
goal: {p: [4, 0], yaw: -3.0, v: [0, 0], yaw_rate: 0}
cost: {type: nmpc, weights: {p: 1, yaw: 1, u: 0.1}}
bounds: {p: {lower: [-1, -1], upper: [5, 3]}}
obstacles: [{center: [2, 0], radius: 0.3, margin: 0.1}]
)",
                                               "planar.yaml");
  const core::Ocp ocp = build_planning_ocp(s);
  EXPECT_EQ(ocp.nx(), 6);
  EXPECT_EQ(s.obstacles[0].center, Eigen::Vector3d(2, 0, 0));
  const core::Trajectory g = initial_guess(s, ocp);
  EXPECT_NEAR(g.x(0, 10), 2.0, 1e-12);
  EXPECT_NEAR(g.x(1, 10), 0.7, 1e-12);  // round on +y, the side with more room (3 m vs 1 m)
  EXPECT_NEAR(g.x(2, 10), 3.0 + 0.5 * (2.0 * std::numbers::pi - 6.0), 1e-12);  // yaw along the short way round
  EXPECT_GE(ocp.min_obstacle_clearance(g.x), -1e-12);
  // controller.attitude_error needs a quaternion orientation (the planar yaw is an angle).
  Scenario psi = s;
  psi.controller.attitude_error = core::AttitudeResidual::psi;
  try {
    (void)build_nmpc_ocp(psi);
    ADD_FAILURE() << "psi accepted on a planar model";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "controller.attitude_error");
  }
  EXPECT_EQ(load_error(R"(model: {family: planar}
initial: {p: [0, 0, 0]}
cost: {weights: {p: 1}}
)"),
            "bad.yaml:2: initial.p: must have 2 entries (got 3)");
}

struct BadCase {
  std::string what, from, to, message;
};

TEST(Scenario, ObstacleBackoffInflatesTheNmpcBarrierOnly) {
  Scenario s = load_scenario(resolve_scenario("obstacle"));
  ASSERT_FALSE(s.obstacles.empty());
  s.controller.obstacle_backoff = 0.0;
  const double planned = build_planning_ocp(s).obstacles().front().barrier_radius();
  const double nominal = build_nmpc_ocp(s).obstacles().front().barrier_radius();
  s.controller.obstacle_backoff = 0.003;
  EXPECT_NEAR(build_nmpc_ocp(s).obstacles().front().barrier_radius(), nominal + 0.003, 1e-15);
  EXPECT_EQ(build_planning_ocp(s).obstacles().front().barrier_radius(), planned);
  // Read from the file and written back by scenario_yaml.
  const Scenario r = load_scenario_from_string(scenario_yaml(s), "obstacle.yaml");
  EXPECT_EQ(r.controller.obstacle_backoff, 0.003);
}

TEST(Scenario, MalformedFilesNameTheField) {
  const std::vector<BadCase> cases = {
      {"unknown top-level key", "name: base", "name: base\nobstacle: []", "bad.yaml:2: obstacle: unknown key"},
      {"typo in nested key", "  weights:", "  weigths: {p: 1}\n  weights:", "bad.yaml:9: cost.weigths: unknown key"},
      {"misspelt required key", "  weights:", "  weigths:", "bad.yaml:9: cost.weigths: unknown key"},
      {"misspelt horizon key", "knots: 11", "knot: 11", "bad.yaml:5: horizon.knot: unknown key"},
      {"misspelt bound side", "lower: [-2", "lowr: [-2", "bad.yaml:12: bounds.p.lowr: unknown key"},
      {"misspelt controller key", "name: base", "name: base\ncontroller: {W_P: 1}",
       "bad.yaml:2: controller.W_P: unknown key"},
      {"negative obstacle back-off", "name: base", "name: base\ncontroller: {obstacle_backoff: -0.003}",
       "bad.yaml:2: controller.obstacle_backoff: must be non-negative (got -0.003)"},
      {"unknown obstacle key", "radius: 0.2}", "radius: 0.2, colour: red}",
       "bad.yaml:14: obstacles[0].colour: unknown key"},
      {"string for a number", "dt: 0.1", "dt: fast", "bad.yaml:5: horizon.dt: must be a number (got 'fast')"},
      {"wrong vector length", "p: [0, 0, 5], q", "p: [0, 5], q", "bad.yaml:6: initial.p: must have 3 entries (got 2)"},
      {"non-unit quaternion", "q: [1, 0, 0, 0]", "q: [1, 0.1, 0, 0]",
       "bad.yaml:6: initial.q: must be a unit quaternion [w, x, y, z] (norm 1.004987562)"},
      {"lower > upper", "upper: [2, 15, 7]", "upper: [2, -3, 7]",
       "bad.yaml:12: bounds.p: lower bound -1 exceeds upper bound -3 for component py"},
      {"dt <= 0", "dt: 0.1", "dt: 0", "bad.yaml:5: horizon.dt: must be positive (got 0)"},
      {"knots < 2", "knots: 11", "knots: 1", "bad.yaml:5: horizon.knots: must be at least 2 (got 1)"},
      {"radius <= 0", "radius: 0.2", "radius: -1", "bad.yaml:14: obstacles[0].radius: must be positive (got -1)"},
      {"negative margin", "radius: 0.2", "radius: 0.2, margin: -0.1",
       "bad.yaml:14: obstacles[0].margin: must be non-negative (got -0.1)"},
      {"unknown family", "family: freeflyer", "family: blimp",
       "bad.yaml:3: model.family: unknown model family 'blimp' (known: "},
      {"unknown configuration", "configuration: single", "configuration: triple",
       "bad.yaml:4: model.configuration: unknown value 'triple' (expected one of: single, payload, formation, pair)"},
      {"unknown group in weights", "q: 400, w", "qq: 400, w",
       "bad.yaml:9: cost.weights.qq: unknown state group 'qq' (model freeflyer has p, v, q, w, and u for the inputs)"},
      {"unknown group in goal", "goal: {p: [0, 5, 5]", "goal: {x: [0, 5, 5]",
       "bad.yaml:7: goal.x: unknown state group 'x'"},
      {"input in terminal weights", "  weights:", "  terminal_weights: {u: 1}\n  weights:",
       "bad.yaml:9: cost.terminal_weights.u: the terminal stage has no input"},
      {"negative weight", "u: 100}", "u: -1}", "bad.yaml:9: cost.weights.u: must be non-negative (got -1)"},
      {"NaN", "dt: 0.1", "dt: .nan", "bad.yaml:5: horizon.dt: must be a number (got '.nan')"},
      {"NaN without dot", "dt: 0.1", "dt: nan", "bad.yaml:5: horizon.dt: must not be NaN"},
      {"infinite initial value", "p: [0, 0, 5], q", "p: [0, .inf, 5], q",
       "bad.yaml:6: initial.p: must be finite (got inf)"},
      {"missing required key", "  configuration: single\n", "",
       "bad.yaml:3: model: needs configuration (single | payload | formation | pair) or assembly"},
      {"missing cost", "cost:\n  weights: {p: 10, v: 10, q: 400, w: 400, u: 100}\n", "",
       "bad.yaml:1: missing required key 'cost'"},
      {"unknown unit", "unit: rpm", "unit: rps",
       "bad.yaml:11: bounds.u.unit: unknown input unit 'rps' (expected N or rpm)"},
      {"unit on a state group", "upper: [2, 15, 7]}", "upper: [2, 15, 7], unit: rpm}",
       "bad.yaml:12: bounds.p.unit: unknown key"},
      {"unknown backend", "name: base", "name: base\nplanner: {backend: snopt}",
       "bad.yaml:2: planner.backend: unknown value 'snopt' (expected one of: ipopt, altro, rti, nlopt-slsqp)"},
      {"unknown transcription", "name: base", "name: base\nplanner: {transcription: pseudospectral}",
       "bad.yaml:2: planner.transcription: unknown value 'pseudospectral'"},
      {"controller N = 0", "name: base", "name: base\ncontroller: {N: 0}",
       "bad.yaml:2: controller.N: must be at least 1 (got 0)"},
      {"controller ts <= 0", "name: base", "name: base\ncontroller: {ts: -0.1}",
       "bad.yaml:2: controller.ts: must be positive (got -0.1)"},
      {"both terminal forms", "  weights:", "  terminal_factor: 2\n  terminal_weights: {p: 1}\n  weights:",
       "bad.yaml:10: cost.terminal_weights: cannot be combined with cost.terminal_factor"},
      {"obstacles not a list", "obstacles:\n  - {center: [0, 2.5, 5], radius: 0.2}", "obstacles: {center: [0, 2.5, 5]}",
       "bad.yaml:13: obstacles: must be a list of obstacles"},
      {"start inside an obstacle", "center: [0, 2.5, 5]", "center: [0, 0.5, 5]",
       "bad.yaml:14: obstacles[0]: the initial position is inside the safety barrier (0.7 m deep)"},
      {"goal inside an obstacle", "center: [0, 2.5, 5]", "center: [0, 5.5, 5]",
       "bad.yaml:14: obstacles[0]: the goal position is inside the safety barrier"},
      {"goal outside the bounds", "goal: {p: [0, 5, 5]", "goal: {p: [0, 16, 5]",
       "bad.yaml:7: goal.p: goal[py]: value 16 is outside the state bounds [-1, 15]"},
      {"start outside the bounds", "p: [0, 0, 5], q", "p: [0, 0, 8], q",
       "bad.yaml:6: initial.p: component pz = 8 is outside the bounds [3, 7] of bounds.p"},
      {"YAML syntax", "name: base", "name: [base", "bad.yaml:"},
      {"unknown simulation key", "name: base", "name: base\nsimulation: {duraton: 3}",
       "bad.yaml:2: simulation.duraton: unknown key"},
      {"unknown delay mode", "name: base", "name: base\nsimulation: {delay: random}",
       "bad.yaml:2: simulation.delay: unknown value 'random' (expected one of: measured, constant, zero)"},
      {"constant delay without its value", "name: base", "name: base\nsimulation: {delay: constant}",
       "bad.yaml:2: simulation: simulation.delay: constant needs delay_s"},
      {"delay_s without constant", "name: base", "name: base\nsimulation: {delay_s: 0.01}",
       "bad.yaml:2: simulation.delay_s: only with simulation.delay: constant"},
      {"delay as long as ts", "name: base", "name: base\nsimulation: {delay: constant, delay_s: 0.1}",
       "bad.yaml:2: simulation.delay_s: must be shorter than controller.ts (0.1 s)"},
      {"negative noise", "name: base", "name: base\nsimulation: {noise: {p: -1}}",
       "bad.yaml:2: simulation.noise.p: must be non-negative (got -1)"},
      {"waypoints with a plan reference", "name: base", "name: base\nsimulation: {waypoints: [{t: 0, p: [0, 1, 5]}]}",
       "bad.yaml:2: simulation.waypoints: waypoints need simulation.reference: setpoint"},
      {"waypoint times", "name: base",
       "name: base\nsimulation: {reference: setpoint, waypoints: [{t: 2, p: [0, 1, 5]}, {t: 1, p: [0, 2, 5]}]}",
       "bad.yaml:2: simulation.waypoints[1].t: waypoint times must increase"},
      {"waypoint group", "name: base", "name: base\nsimulation: {reference: setpoint, waypoints: [{t: 0, pos: [0, 1, 5]}]}",
       "bad.yaml:2: simulation.waypoints[0].pos: unknown state group 'pos'"},
      {"unknown plant configuration", "name: base", "name: base\nsimulation: {plant: {configuration: blimp}}",
       "bad.yaml:2: simulation.plant.configuration: unknown value 'blimp'"},
      {"grasp without then", "name: base", "name: base\nsimulation: {grasp: {tolerance_p: 0.1}}",
       "bad.yaml:2: simulation.grasp: a grasp needs simulation.then"},
      {"controller QP solver", "name: base", "name: base\ncontroller: {qp_solver: osqp}",
       "bad.yaml:2: controller.qp_solver: unknown value 'osqp' (expected one of: structured, condensed)"},
      {"free time min", "horizon: {knots: 11, dt: 0.1}", "horizon: {knots: 11, dt: 0.1, free_time: {min: 0, max: 5}}",
       "bad.yaml:5: horizon.free_time.min: must be positive (got 0)"},
      {"free time max", "horizon: {knots: 11, dt: 0.1}", "horizon: {knots: 11, dt: 0.1, free_time: {min: 5, max: 5}}",
       "bad.yaml:5: horizon.free_time.max: must be > min (got 5 <= 5)"},
      {"free time weight", "horizon: {knots: 11, dt: 0.1}", "horizon: {knots: 11, dt: 0.1, free_time: {min: 1, max: 5, weight: -1}}",
       "bad.yaml:5: horizon.free_time.weight: must be non-negative (got -1)"},
      {"free time limits", "horizon: {knots: 11, dt: 0.1}", "horizon: {knots: 11, dt: 0.1, free_time: {min: 1}}",
       "bad.yaml:5: horizon.free_time: needs min and max [s]"},
      {"free time key", "horizon: {knots: 11, dt: 0.1}", "horizon: {knots: 11, dt: 0.1, free_time: {min: 1, max: 2, T: 3}}",
       "bad.yaml:5: horizon.free_time.T: unknown key"},
      {"controller attitude error", "name: base", "name: base\ncontroller: {attitude_error: quat}",
       "bad.yaml:2: controller.attitude_error: unknown value 'quat' (expected one of: raw, dtheta, psi, e_R, log)"},
      {"controller bounds group", "name: base", "name: base\ncontroller: {bounds: {x: [0, 1]}}",
       "bad.yaml:2: controller.bounds.x: unknown state group 'x'"},
      {"soft family", "name: base", "name: base\ncontroller: {soft: {walls: {}}}",
       "bad.yaml:2: controller.soft.walls: unknown constraint family (expected obstacles or state_bounds)"},
      {"soft weight", "name: base", "name: base\ncontroller: {soft: {obstacles: {l1: -1}}}",
       "bad.yaml:2: controller.soft.obstacles.l1: must be non-negative (got -1)"},
      {"soft key", "name: base", "name: base\ncontroller: {soft: {obstacles: {L1: 5}}}",
       "bad.yaml:2: controller.soft.obstacles.L1: unknown key"},
      {"soft scheme", "name: base", "name: base\ncontroller: {scheme: ipopt, soft: {obstacles: {}}}",
       "bad.yaml:2: controller.soft: soft constraints are priced by the rti and sqp schemes only"},
  };
  for (const BadCase& c : cases) {
    SCOPED_TRACE(c.what);
    const std::string message = load_error(edited(c.from, c.to));
    EXPECT_EQ(message.substr(0, c.message.size()), c.message) << message;
  }
}

// Regression (fuzz_scenario): a list, a map or null as a map key is valid YAML,
// but yaml-cpp's key conversion threw YAML::TypedBadConversion out of the loader.
// It is a ValidationError at the key's line now.
TEST(Scenario, SoftConstraintsReachTheNmpcOcpAndReadBack) {
  // The shipped experiment's barriers are soft; without controller.soft they are hard.
  EXPECT_TRUE(build_nmpc_ocp(load_scenario(resolve_scenario("obstacle"))).has_soft_constraints());
  Scenario hard = load_scenario(resolve_scenario("obstacle"));
  hard.controller.soft_obstacles.reset();
  EXPECT_FALSE(build_nmpc_ocp(hard).has_soft_constraints());
  std::string text = scenario_yaml(hard);
  const auto at = text.find("controller:\n");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 12, "  soft: {obstacles: {}, state_bounds: {l1: 50, l2: 0}}\n");
  const Scenario soft = load_scenario_from_string(text, "soft.yaml");
  ASSERT_TRUE(soft.controller.soft_obstacles.has_value());
  EXPECT_EQ(*soft.controller.soft_obstacles, (core::SoftPenalty{1000.0, 100.0}));  // the documented defaults
  EXPECT_EQ(*soft.controller.soft_state_bounds, (core::SoftPenalty{50.0, 0.0}));
  const core::Ocp ocp = build_nmpc_ocp(soft);
  EXPECT_TRUE(ocp.has_soft_constraints());
  EXPECT_EQ(ocp.path_constraints().at(0).soft, soft.controller.soft_obstacles);
  EXPECT_EQ(ocp.state_bounds_soft(), soft.controller.soft_state_bounds);
  // Planning stays hard, and the soft section is not a planning input.
  EXPECT_FALSE(build_planning_ocp(soft).has_soft_constraints());
  const Scenario back = load_scenario_from_string(scenario_yaml(soft), "back.yaml");
  EXPECT_EQ(back.controller.soft_obstacles, soft.controller.soft_obstacles);
  EXPECT_EQ(back.controller.soft_state_bounds, soft.controller.soft_state_bounds);
  EXPECT_EQ(scenario_yaml(back), scenario_yaml(soft));
}

TEST(Scenario, NonScalarMapKeysAreValidationErrors) {
  EXPECT_EQ(load_error(edited("{p: 10, v: 10,", "{p: 10, [0, 2.5]: 10,")),
            "bad.yaml:9: cost.weights: map keys must be names, not a list");
  EXPECT_EQ(load_error(edited("name: base", "name: base\n{a: 1}: 2")), "bad.yaml:2: map keys must be names, not a map");
  EXPECT_EQ(load_error(edited("name: base", "name: base\n~: 2")), "bad.yaml:2: map keys must be names, not null");
  EXPECT_EQ(load_error(edited("name: base", "name: base\nplanner: {options: {[max_iter]: 5}}")),
            "bad.yaml:2: planner.options: map keys must be names, not a list");
}

// Regression: knots and controller.N had no upper limit, so "knots: 999999999"
// sized the planning OCP's per-knot storage at gigabytes (std::bad_alloc, or an
// out-of-memory kill) instead of being a bad value.
TEST(Scenario, AbsurdHorizonsAreValidationErrors) {
  EXPECT_EQ(load_error(edited("knots: 11", "knots: 999999999")),
            "bad.yaml:5: horizon.knots: must be at most 100000 (got 999999999)");
  EXPECT_EQ(load_error(edited("name: base", "name: base\ncontroller: {N: 1000000}")),
            "bad.yaml:2: controller.N: must be at most 10000 (got 1000000)");
  EXPECT_EQ(load_scenario_from_string(edited("knots: 11", "knots: 100000"), "big.yaml").knots, 100000);
}

// Regression (review for fuzzing): the freeflyer family accepted an infinite
// clearance radius (only a negative one was rejected).
TEST(Scenario, ClearanceRadiusMustBeFinite) {
  EXPECT_EQ(load_error(edited("configuration: single", "configuration: single\n  clearance_radius: .inf")),
            "bad.yaml:5: model.clearance_radius: must be finite and non-negative (got inf)");
}

TEST(Scenario, ErrorsFromFilesCarryTheFileName) {
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/typo_scenario.yaml";
  {
    std::ofstream out(path);
    out << edited("  weights:", "  weigths: {p: 1}\n  weights:");
  }
  try {
    (void)load_scenario(path);
    ADD_FAILURE() << "loaded";
  } catch (const core::ValidationError& e) {
    EXPECT_STREQ(e.what(), "typo_scenario.yaml:9: cost.weigths: unknown key");
  }
  {
    std::ofstream out(path);
    out << kBase;
  }
  const Scenario s = load_scenario(path);
  EXPECT_EQ(s.file, path);
  EXPECT_EQ(s.name, "base");
  EXPECT_EQ(resolve_scenario(path), path);  // an existing path is itself
  std::filesystem::remove(path);
  EXPECT_THROW((void)load_scenario(path), core::ValidationError);
}

TEST(Scenario, ResolveFindsShippedFilesAndListsThemOtherwise) {
  const std::string step = resolve_scenario("step");
  EXPECT_EQ(step, scenario_directory() + "/step.yaml");
  EXPECT_TRUE(std::filesystem::is_regular_file(step));
  EXPECT_EQ(resolve_scenario("step.yaml"), step);
  try {
    (void)resolve_scenario("stpe");
    ADD_FAILURE() << "resolved";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(std::string(e.what()),
              "scenario: no file or shipped scenario 'stpe' (shipped: "
              "appearing_obstacle, car_parallel_park, cartpole_swingup, chain_of_masses, crossing_obstacle, formation_approach, formation_payload, formation_transport, obstacle, obstacle_min_time, obstacle_payload, online_obstacle, planar_slalom, quadrotor_obstacles, roll90, step, step_min_time, step_payload, step_unconstrained, three_vehicle_payload, three_vehicle_transport, two_obstacles, unmodelled_payload, waypoint_step, yaw170)");
  }
}

TEST(Scenario, ProgrammaticScenarioErrorsKeepTheOcpField) {
  Scenario s = load_scenario_from_string(kBase, "base.yaml");
  s.locations.clear();
  s.obstacles[0].center = Eigen::Vector3d(0, 0, 5);
  try {
    (void)build_planning_ocp(s);
    ADD_FAILURE() << "built";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "obstacles[0]");
  }
  // lb > ub set in code is caught by the OCP, not by a crash.
  Scenario t = load_scenario_from_string(kBase, "base.yaml");
  t.bounds.input_lower[2] = 1.0;
  t.bounds.input_upper[2] = 0.0;
  try {
    (void)build_planning_ocp(t);
    ADD_FAILURE() << "built";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(std::string(e.what()).substr(0, 21), "base.yaml:11: bounds.") << e.what();
  }
}

}  // namespace
}  // namespace ocplab::problems
