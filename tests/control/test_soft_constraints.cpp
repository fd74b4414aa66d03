// controller.soft on the plant: a free-flyer whose true start lies 5 cm inside the
// obstacle's barrier (the NMPC is asked to hold that position) is steered out by
// the soft barrier, on the optimal path at every tick and on the fast path inside.  With the hard barrier the
// same start makes the QP infeasible; the RTI then solves it with its state and
// path rows relaxed (source relaxed) and steers out as well, never open loop.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "control/experiment.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {
namespace {

struct Flown {
  ExperimentResult result;
  double depth = 0.0;  // how far inside the barrier the plant started [m]
};

Flown fly(std::optional<core::SoftPenalty> soft) {
  problems::Scenario s = problems::load_scenario(problems::resolve_scenario("obstacle"));
  const core::SphereObstacle& o = s.obstacles.at(0);
  const double inside = 0.05;
  // The start 5 cm inside the barrier on the line to the obstacle's center.
  Eigen::VectorXd error = Eigen::VectorXd::Zero(12);
  error[1] = (o.center - s.initial_state.head<3>()).norm() - o.barrier_radius() + inside;
  Eigen::VectorXd hold = s.initial_state;
  hold[1] += error[1];
  s.simulation.reference = problems::Scenario::Simulation::Reference::setpoint;
  s.simulation.waypoints = {{0.0, hold}};
  s.simulation.duration = 3.0;
  s.controller.soft_obstacles = soft;
  ExperimentOptions options;
  options.perturbation.initial_error = error;
  const PlanProvider no_plan = [](const problems::Scenario&) -> backends::OcpResult {
    throw std::logic_error("a set-point run plans nothing");
  };
  Flown f{run_experiment(s, no_plan, options), 0.0};
  const Eigen::Vector3d p0 = s.initial_state.head<3>() + error.head<3>();
  f.depth = o.barrier_radius() - (p0 - o.center).norm();
  return f;
}

double clearance(const problems::Scenario& s, const LoopRecord& r) {
  const core::SphereObstacle& o = s.obstacles.at(0);
  return (r.x.head<3>() - o.center).norm() - o.barrier_radius();
}

TEST(SoftConstraints, AStartInsideTheBarrierIsSteeredOutOnTheOptimalPath) {
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario("obstacle"));
  const Flown soft = fly(core::SoftPenalty{1000.0, 100.0});
  ASSERT_TRUE(soft.result.status.ok()) << soft.result.status.message;
  ASSERT_NEAR(soft.depth, 0.05, 1e-9);
  ASSERT_FALSE(soft.result.records.empty());
  EXPECT_LT(clearance(s, soft.result.records.front()), -0.04);  // the first tick is measured inside
  int first_out = -1;
  for (std::size_t k = 0; k < soft.result.records.size(); ++k) {
    const LoopRecord& r = soft.result.records[k];
    EXPECT_EQ(r.step.status, core::StatusCode::success) << "t " << r.t << ": " << r.step.message;
    EXPECT_EQ(r.step.source, backends::rti::ControlSource::optimal) << "t " << r.t;
    if (first_out < 0 && clearance(s, r) >= -1e-3) first_out = static_cast<int>(k);
  }
  // Out (to 1 mm) within 6 ticks (0.6 s; 5 when measured here) and it stays out;
  // once out, the soft rows hold at zero slack and the feedback is back on the fast path.
  ASSERT_GE(first_out, 0) << "never left the barrier";
  EXPECT_LE(first_out, 6);
  int fast = 0, after = 0;
  for (std::size_t k = static_cast<std::size_t>(first_out); k < soft.result.records.size(); ++k) {
    EXPECT_GE(clearance(s, soft.result.records[k]), -1e-3) << "t " << soft.result.records[k].t;
    fast += soft.result.records[k].step.fast_path;
    ++after;
  }
  EXPECT_GE(fast, after * 9 / 10) << fast << " of " << after << " ticks after the exit on the fast path";
  // The summary counts the ticks whose QP let the barrier give way, and the deepest slack.
  const ExperimentSummary& sm = soft.result.summary;
  EXPECT_GE(sm.soft_active_steps, 1);
  EXPECT_LE(sm.soft_active_steps, first_out + 1);
  EXPECT_GT(sm.max_slack, kSoftActiveSlack);
  EXPECT_GT(soft.result.records.front().step.max_slack, kSoftActiveSlack);
  EXPECT_EQ(soft.result.records.back().step.max_slack, 0.0);  // out: zero slack
  // Inside, the violated soft rows are priced on the fast path too (penalty rows of
  // the active-set recursion): only the cold first tick may need the interior point method.
  int inside_fast = 0, inside = 0;
  for (const LoopRecord& r : soft.result.records) {
    if (r.step.max_slack <= kSoftActiveSlack) continue;
    ++inside;
    inside_fast += r.step.fast_path;
  }
  EXPECT_GE(inside, 2);
  EXPECT_GE(inside_fast, inside - 1) << inside_fast << " of " << inside << " soft-active ticks on the fast path";
  // The same start with the hard barrier: infeasible QPs, solved relaxed (closed loop).
  const Flown hard = fly(std::nullopt);
  ASSERT_TRUE(hard.result.status.ok()) << hard.result.status.message;
  int relaxed = 0, hard_out = -1, off_fast = 0;
  for (std::size_t k = 0; k < hard.result.records.size(); ++k) {
    const LoopRecord& r = hard.result.records[k];
    EXPECT_FALSE(backends::rti::is_open_loop(r.step.source)) << "t " << r.t << ": " << r.step.message;
    relaxed += r.step.source == backends::rti::ControlSource::relaxed;
    off_fast += !r.step.fast_path;
    if (hard_out < 0 && clearance(s, r) >= -1e-3) hard_out = static_cast<int>(k);
  }
  EXPECT_GE(relaxed, 1) << "the hard barrier should have made the QP infeasible";
  EXPECT_EQ(hard.result.summary.relaxed_steps, relaxed);
  // A relaxed solve is an interior point solve: those ticks are off the fast path, and the summary counts them.
  EXPECT_GE(off_fast, relaxed);
  EXPECT_EQ(hard.result.summary.off_fast_path_steps, off_fast);
  ASSERT_GE(hard_out, 0) << "never left the barrier";
  EXPECT_LE(hard_out, 6);
  EXPECT_LE(relaxed, hard_out + 1);  // relaxed only while the start is inside
}

}  // namespace
}  // namespace ocplab::control
