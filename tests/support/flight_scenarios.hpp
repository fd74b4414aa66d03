#pragma once
// Experiments for the closed-loop tests: shipped scenarios turned into short
// set-point runs, and plans that hold the start (no offline solve).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "backends/solver.hpp"
#include "control/experiment.hpp"
#include "problems/scenario.hpp"

namespace ocplab::testing {

inline problems::Scenario shipped(const std::string& name) {
  return problems::load_scenario(problems::resolve_scenario(name));
}

/// The scenario as a set-point experiment of `duration` seconds with a 0.3 m step along y.
inline problems::Scenario setpoint_run(problems::Scenario s, double duration) {
  using Simulation = problems::Scenario::Simulation;
  s.simulation.reference = Simulation::Reference::setpoint;
  s.simulation.duration = duration;
  Simulation::Waypoint w;
  w.t = 0.0;
  w.state = s.initial_state;
  w.state[1] += 0.3;
  s.simulation.waypoints = {w};
  return s;
}
inline problems::Scenario setpoint_run(const std::string& name, double duration) {
  return setpoint_run(shipped(name), duration);
}

/// A plan that holds the scenario's initial state for `seconds`.
inline backends::OcpResult hold_plan(const problems::Scenario& s, double seconds) {
  backends::OcpResult r;
  const int knots = static_cast<int>(std::lround(seconds / s.dt)) + 1;
  r.trajectory.x = s.initial_state.replicate(1, knots);
  r.trajectory.u = Eigen::MatrixXd::Zero(s.model.model->nu(), knots - 1);
  for (int k = 0; k < knots; ++k) r.trajectory.t.push_back(k * s.dt);
  return r;
}

/// An approach, grasp and transport run: two phases of `vehicles` controllers each, the
/// transport `transport` entered at the grasp once the approach plan (`plan_end` s) has
/// ended, one model switch per controller, linear and angular momentum kept to 1e-9.
inline void expect_grasp_and_transport(const control::ExperimentResult& r, std::size_t vehicles,
                                       const std::string& transport, double plan_end) {
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_EQ(r.phases.size(), 2u);
  EXPECT_EQ(r.phases[0].controllers.size(), vehicles);
  EXPECT_EQ(r.phases[1].controllers.size(), vehicles);
  EXPECT_EQ(r.phases[1].scenario, transport);
  EXPECT_GE(r.grasp.t, plan_end - 1e-9);
  EXPECT_EQ(r.grasp.model_switches, static_cast<int>(vehicles));
  EXPECT_NEAR(r.phases[1].t_start, r.grasp.t, 1e-12);
  const double scale_l = std::max(1e-6, r.grasp.linear_momentum_before.norm());
  const double scale_h = std::max(1e-6, r.grasp.angular_momentum_before.norm());
  EXPECT_LE((r.grasp.linear_momentum_after - r.grasp.linear_momentum_before).norm(), 1e-9 * scale_l + 1e-12);
  EXPECT_LE((r.grasp.angular_momentum_after - r.grasp.angular_momentum_before).norm(), 1e-9 * scale_h + 1e-12);
}

}  // namespace ocplab::testing
