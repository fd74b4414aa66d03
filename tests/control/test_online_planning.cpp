// Online planning (simulation.reference: online) and moving obstacles on the plant:
// the one-obstacle flight with no offline plan, a sphere crossing the path (and the
// same flight without re-planning, which does not keep its clearance), the threaded
// planner's latency accounting, and bad input.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <limits>

#include "control/experiment.hpp"
#include "control/online_planner.hpp"
#include "control/plan_cache.hpp"
#include "control/run_output.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

#ifdef NDEBUG
constexpr bool kOptimized = true;
#else
constexpr bool kOptimized = false;
#endif

const PlanProvider kNoPlan = [](const Scenario&) -> backends::OcpResult {
  throw std::logic_error("an online run asks no offline plan");
};

Scenario shipped(const std::string& name) { return problems::load_scenario(problems::resolve_scenario(name)); }

/// The distance of the last record's position from the goal's.
double final_error(const Scenario& s, const ExperimentResult& r) {
  return (r.records.back().x.head<3>() - s.goal_state.head<3>()).norm();
}

int count(const ExperimentResult& r, const std::string& outcome, const std::string& trigger = "") {
  int n = 0;
  for (const OnlinePlanRecord& p : r.online_plans) {
    n += p.outcome == outcome && (trigger.empty() || p.trigger == trigger) ? 1 : 0;
  }
  return n;
}

TEST(OnlinePlanning, TheObstacleFlightWithNoOfflinePlanSettlesAsWellAsTheOfflineOne) {
  if (!kOptimized) GTEST_SKIP() << "two 100 s flights and about 20 ALTRO plans: Release builds only";
  Scenario online = shipped("online_obstacle");
  online.simulation.online.synchronous = true;  // deterministic: used 0.3 s after the trigger tick
  online.simulation.online.latency_s = 0.3;
  const ExperimentResult r = run_experiment(online, kNoPlan);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_GE(r.summary.min_obstacle_clearance_m, 0.0);
  // Re-planned in flight, every plan used, each no earlier than its latency allows.
  EXPECT_GE(static_cast<int>(r.online_plans.size()), 15);
  EXPECT_EQ(count(r, "failed") + count(r, "late"), 0);
  for (const OnlinePlanRecord& p : r.online_plans) {
    if (p.id == 0 || p.outcome != "used") continue;
    EXPECT_GE(p.t_used + 1e-9, p.t_start + 0.3) << "plan " << p.id;
    EXPECT_LT(p.t_used, p.t_start + 0.3 + online.controller.ts + 1e-9) << "plan " << p.id;
  }
  ASSERT_EQ(r.online_ticks.size(), r.records.size());
  double max_age = 0.0;
  for (const OnlineTick& t : r.online_ticks) max_age = std::max(max_age, t.plan_age_s);
  EXPECT_LE(max_age, online.simulation.online.period_s + 0.3 + online.controller.ts + 1e-9);

  // Against the offline plan's flight of the same problem (scenario `obstacle`, planned by ALTRO).
  Scenario offline = shipped("obstacle");
  offline.planner.backend = "altro";
  const PlanProvider plan = [](const Scenario& s) {
    PlanCacheOptions o;
    o.use_cache = false;
    return cached_plan(s, o);
  };
  const ExperimentResult f = run_experiment(offline, plan);
  ASSERT_TRUE(f.status.ok()) << f.status.message;
  const double e_online = final_error(online, r), e_offline = final_error(offline, f);
  RecordProperty("final_error_online_m", std::to_string(e_online));
  RecordProperty("final_error_offline_m", std::to_string(e_offline));
  EXPECT_LE(e_online, std::max(1.5 * e_offline, 0.01)) << "online " << e_online << " offline " << e_offline;
}

/// The smallest clearance of the reference flown (stage 0 of each record) from the obstacles.
double reference_clearance(const Scenario& s, const ExperimentResult& r) {
  double best = std::numeric_limits<double>::infinity();
  for (const LoopRecord& rec : r.records) {
    for (const core::SphereObstacle& o : s.obstacles) {
      if (o.active_at(rec.t)) best = std::min(best, (rec.x_ref.head<3>() - o.center_at(rec.t)).norm() - o.barrier_radius());
    }
  }
  return best;
}

TEST(OnlinePlanning, ReplanningIsWhatKeepsTheCrossingSphereOffThePlan) {
  if (!kOptimized) GTEST_SKIP() << "three 100 s flights with re-plans: Release builds only";
  Scenario s = shipped("crossing_obstacle");
  s.simulation.online.synchronous = true;
  s.simulation.online.latency_s = 0.3;
  const ExperimentResult with = run_experiment(s, kNoPlan);
  ASSERT_TRUE(with.status.ok()) << with.status.message;
  EXPECT_GE(with.summary.min_obstacle_clearance_m, 0.0);
  EXPECT_GE(count(with, "used", "obstacle"), 3);  // the sphere's motion triggered re-plans
  EXPECT_LT(with.summary.error("p").max, 0.5);     // and the vehicle flew its plans
  EXPECT_LT(final_error(s, with), 0.05);

  // Without re-planning the first plan (made with the sphere 3 m off the path) runs
  // through it: the NMPC's own barrier (the sphere where it will be along the
  // prediction) keeps the vehicle out, but only by leaving that plan by metres.
  Scenario once = s;
  once.simulation.online.replan = false;
  const ExperimentResult r1 = run_experiment(once, kNoPlan);
  ASSERT_EQ(r1.online_plans.size(), 1u);
  EXPECT_LT(reference_clearance(once, r1), -1.0);
  EXPECT_GT(r1.summary.error("p").max, 1.0);
  RecordProperty("p_max_without_replanning_m", std::to_string(r1.summary.error("p").max));

  // The thesis's NMPC (no barriers) on that plan collides.
  Scenario blind = once;
  blind.controller.obstacles = false;
  const ExperimentResult r2 = run_experiment(blind, kNoPlan);
  EXPECT_LT(r2.summary.min_obstacle_clearance_m, -0.5);
}

TEST(OnlinePlanning, AnObstacleThatAppearsTriggersAReplanAndIsKeptClear) {
  if (!kOptimized) GTEST_SKIP() << "a 100 s flight with re-plans: Release builds only";
  Scenario s = shipped("appearing_obstacle");
  s.simulation.online.synchronous = true;
  s.simulation.online.latency_s = 0.3;
  const core::SphereObstacle& o = s.obstacles.at(0);
  ASSERT_DOUBLE_EQ(o.from, 8.0);
  const ExperimentResult r = run_experiment(s, kNoPlan);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_GE(r.summary.min_obstacle_clearance_m, 0.0);
  bool replanned = false;
  for (const OnlinePlanRecord& p : r.online_plans) {
    if (p.trigger == "obstacle") {
      EXPECT_NEAR(p.t_start, 8.0, s.controller.ts + 1e-9);  // at the tick it appeared
      EXPECT_EQ(p.outcome, "used");
      replanned = true;
    }
  }
  EXPECT_TRUE(replanned);
  EXPECT_LT(final_error(s, r), 0.05);
}

TEST(OnlinePlanning, AThreadedPlanIsUsedFromTheTickAfterItsMeasuredLatency) {
  Scenario s = shipped("online_obstacle");
  s.simulation.duration = 12.0;
  s.simulation.online.period_s = 4.0;
  s.simulation.online.dt = 1.0;
  const ExperimentResult r = run_experiment(s, kNoPlan);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  EXPECT_EQ(r.summary.steps, 120);  // no tick skipped or added while plans were in flight
  ASSERT_GE(r.online_plans.size(), 3u);
  int used = 0;
  for (const OnlinePlanRecord& p : r.online_plans) {
    if (p.id == 0 || p.outcome == "superseded") continue;
    EXPECT_GT(p.latency_s, 0.0);
    EXPECT_NEAR(p.t_available, p.t_start + p.latency_s, 1e-9);
    if (p.outcome != "used") continue;
    ++used;
    // The first tick at or after it was available.
    EXPECT_GE(p.t_used + 1e-9, p.t_available) << "plan " << p.id;
    EXPECT_LT(p.t_used, p.t_available + s.controller.ts + 1e-6) << "plan " << p.id;
  }
  EXPECT_GE(used, 2);
  const StepTable table = steps_table(s, r);
  bool has_age = false;
  for (const StepTable::Column& c : table.columns) has_age = has_age || c.name == "plan_age_s";
  EXPECT_TRUE(has_age);
}

TEST(OnlinePlanning, StopEndsAnInFlightPlan) {
  Scenario s = shipped("online_obstacle");
  s.simulation.online.dt = 0.25;  // 401 knots: still in flight when stopped at once
  OnlinePlanner planner(s);
  const backends::OcpResult first = planner.first_plan(0.0, s.initial_state);
  ASSERT_TRUE(first.summary.status.ok()) << first.summary.status.message;
  OnlineTick tick;
  (void)planner.update(s.simulation.online.period_s, s.initial_state, tick);
  ASSERT_STREQ(tick.event, "started");
  ASSERT_TRUE(tick.in_flight);
  const auto t0 = std::chrono::steady_clock::now();
  planner.stop();
  const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(planner.plans().back().outcome, "superseded");
  EXPECT_LT(waited, first.summary.solve_time_s + 1.0);  // stopped at an iteration, not solved to the end
}

TEST(OnlinePlanning, BadSettingsAreRejectedWithTheFieldNamed) {
  const auto error_of = [](const std::string& yaml) -> std::string {
    try {
      (void)problems::load_scenario_from_string(yaml, "bad");
    } catch (const core::ValidationError& e) {
      return e.field();
    }
    return "";
  };
  Scenario base = shipped("online_obstacle");
  const std::string text = base.source_yaml;
  const auto with = [&](const std::string& from, const std::string& to) {
    const std::size_t i = text.find(from);
    EXPECT_NE(i, std::string::npos) << from;
    return text.substr(0, i) + to + text.substr(i + from.size());
  };
  EXPECT_NE(error_of(with("reference: online", "reference: plan")).find("simulation.online"), std::string::npos);
  EXPECT_NE(error_of(with("backend: altro, dt", "backend: fast, dt")).find("simulation.online.backend"), std::string::npos);
  EXPECT_NE(error_of(with("dt: 0.5", "dt: -1")).find("simulation.online.dt"), std::string::npos);
  EXPECT_NE(error_of(with("period_s: 5", "period: 5")).find("simulation.online.period"), std::string::npos);
  // A moving obstacle that starts on the vehicle; a path going back in time.
  EXPECT_NE(error_of(with("{center: [0, 5, 5], radius: 1, margin: 0.5}",
                          "{center: [0, 1, 5], velocity: [0, 0.1, 0], radius: 1, margin: 0.5}"))
                .find("obstacles[0]"),
            std::string::npos);
  EXPECT_NE(error_of(with("{center: [0, 5, 5], radius: 1, margin: 0.5}",
                          "{path: [{t: 0, center: [0, 5, 5]}, {t: 0, center: [1, 5, 5]}], radius: 1}"))
                .find("obstacles[0].path[1].t"),
            std::string::npos);
  EXPECT_NE(error_of(with("{center: [0, 5, 5], radius: 1, margin: 0.5}",
                          "{center: [0, 5, 5], radius: 1, from: 10, until: 5}"))
                .find("obstacles[0].until"),
            std::string::npos);

  {
    // A free-time plan has no stage times to put a moving obstacle at.
    std::string t = with("{center: [0, 5, 5], radius: 1, margin: 0.5}", "{center: [0, 5, 5], velocity: [0.1, 0, 0], radius: 1}");
    const std::size_t i = t.find("  dt: 0.1\n");
    ASSERT_NE(i, std::string::npos);
    t.insert(i + 10, "  free_time: {min: 10, max: 200}\n");
    EXPECT_NE(error_of(t).find("obstacles[0]"), std::string::npos) << error_of(t);
  }
  Scenario short_horizon = base;
  short_horizon.simulation.online.min_horizon_s = 0.1;
  EXPECT_THROW((void)run_experiment(short_horizon, kNoPlan), core::ValidationError);
  // The pair's approach flies two vehicles on their own models: not planned online.
  Scenario pair = shipped("formation_approach");
  pair.simulation.reference = Scenario::Simulation::Reference::online;
  try {
    (void)run_experiment(pair, kNoPlan);
    FAIL() << "online planning of the pair's approach accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.field()).find("simulation.reference"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace ocplab::control
