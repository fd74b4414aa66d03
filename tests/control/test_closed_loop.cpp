// The closed loop and the experiments: every configuration flies, the delay
// modes do what they say (a zero-delay run is the offline simulation of its own
// controls), the grasp keeps momentum and switches the model once, failures end
// with a status, bad settings are rejected with the field named.
#include <gtest/gtest.h>

#include <cmath>
#include <optional>

#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/vehicle.hpp"
#include "problems/scenario.hpp"
#include "tests/support/flight_scenarios.hpp"
#include "control/closed_loop.hpp"
#include "control/experiment.hpp"
#include "sim/plant.hpp"

namespace ocplab::control {
using namespace sim;  // the plant under the loop
namespace {

namespace fr = problems::freeflyer;
using problems::Scenario;

using testing::hold_plan;
using testing::setpoint_run;
using testing::shipped;

void expect_healthy(const ExperimentResult& r, double p_max) {
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_FALSE(r.records.empty());
  for (const LoopRecord& rec : r.records) {
    ASSERT_TRUE(rec.x.allFinite());
    ASSERT_TRUE(rec.u.allFinite());
  }
  EXPECT_EQ(r.summary.non_optimal_steps, 0);
  // The last tick is close to the set point.
  EXPECT_LT(r.records.back().e_p, p_max);
}

TEST(Experiment, EveryConfigurationFliesASetPointStep) {
  struct Case {
    std::string scenario;
    std::size_t controllers;
    double p_max;  // final error after 6 s
  };
  for (const Case& c : {Case{"step", 1, 0.05}, Case{"step_payload", 1, 0.05}, Case{"unmodelled_payload", 1, 0.1},
                        Case{"formation_transport", 2, 0.05}}) {
    SCOPED_TRACE(c.scenario);
    const ExperimentResult r = run_experiment(setpoint_run(c.scenario, 6.0), {});
    expect_healthy(r, c.p_max);
    ASSERT_EQ(r.phases.size(), 1u);
    EXPECT_EQ(r.phases[0].controllers.size(), c.controllers);
    EXPECT_EQ(r.summary.steps, 60);
    EXPECT_EQ(r.records.size(), 60 * c.controllers);
  }
}

TEST(Experiment, CentralFormationControllerDrivesBothVehicles) {
  Scenario s = setpoint_run("formation_transport", 6.0);
  s.controller.formation = "central";
  const ExperimentResult r = run_experiment(s, {});
  expect_healthy(r, 0.05);
  ASSERT_EQ(r.phases[0].controllers.size(), 1u);
  EXPECT_EQ(r.records.front().u.size(), 12);
}

TEST(Experiment, DistributedFormationControllersAgreeOnTheSharedState) {
  const ExperimentResult r = run_experiment(setpoint_run("formation_transport", 3.0), {});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  for (std::size_t k = 0; k + 1 < r.records.size(); k += 2) {
    // Both measure the one rigid cluster; each applies its own 6 inputs.
    EXPECT_EQ((r.records[k].x - r.records[k + 1].x).norm(), 0.0);
    EXPECT_EQ(r.records[k].u.size(), 6);
  }
}

TEST(Experiment, TracksAPlanGivenByTheProvider) {
  Scenario s = shipped("step");
  const ExperimentResult r = run_experiment(s, [](const Scenario& sc) { return hold_plan(sc, 3.0); });
  expect_healthy(r, 0.01);
  EXPECT_EQ(r.summary.steps, 30);
  EXPECT_EQ(r.phases[0].plan_status, "success");
}

TEST(Experiment, FormationApproachGraspAndTransport) {
  // The approach holds the start, which is also the pickup pose, for 2 s; then the
  // payload is grasped and the transport phase flies the joint model.
  Scenario s = shipped("formation_payload");
  for (int i = 0; i < 3; ++i) s.goal_state[i] = s.initial_state[i];
  const auto planner = [](const Scenario& sc) {
    Scenario held = sc;
    if (sc.name == "formation_transport") held.initial_state.head<3>() << 0.0, 0.0, 5.0;
    return hold_plan(held, 2.0);
  };
  const ExperimentResult r = run_experiment(s, planner);
  // Grasped once, when the approach plan had ended, and the model switched once per controller.
  testing::expect_grasp_and_transport(r, 2, "formation_transport", 2.0);
  if (::testing::Test::HasFatalFailure()) return;
  // Before the grasp each vehicle flies the single model (6 inputs) of its own
  // CoM; after it, both measure the formation's common CoM.
  std::size_t before = 0, after = 0;
  for (std::size_t k = 0; k < r.records.size(); ++k) {
    (r.record_phase[k] == 0 ? before : after) += 1;
    if (r.record_phase[k] == 0) {
      EXPECT_GT((r.records[k].x.head<3>() - s.initial_state.head<3>()).norm(), 0.3);
    }
  }
  EXPECT_GT(before, 0u);
  EXPECT_GT(after, 0u);
  for (const LoopRecord& rec : r.records) ASSERT_TRUE(rec.x.allFinite());
  EXPECT_LT(r.records.back().e_p, 0.1);
}

TEST(Experiment, AFailedPlanEndsWithItsStatusAndNoSteps) {
  const auto failing = [](const Scenario&) {
    backends::OcpResult r;
    r.summary.status.code = core::StatusCode::max_iterations;
    r.summary.status.message = "iteration limit";
    return r;
  };
  const ExperimentResult r = run_experiment(shipped("step"), failing);
  EXPECT_EQ(r.status.code, core::StatusCode::max_iterations);
  EXPECT_NE(r.status.message.find("plan of step failed"), std::string::npos) << r.status.message;
  EXPECT_TRUE(r.records.empty());
  EXPECT_EQ(r.summary.steps, 0);
}

TEST(Experiment, AnUnreachablePickupEndsWithNoProgress) {
  Scenario s = shipped("formation_payload");
  s.simulation.grasp_timeout = 0.5;
  // The plan holds the start, 8 m from the pickup: the vehicles never get there.
  const ExperimentResult r = run_experiment(s, [](const Scenario& sc) { return hold_plan(sc, 1.0); });
  EXPECT_EQ(r.status.code, core::StatusCode::no_progress);
  EXPECT_NE(r.status.message.find("pickup"), std::string::npos);
  EXPECT_LT(r.grasp.t, 0.0);
  ASSERT_EQ(r.phases.size(), 1u);
  EXPECT_NEAR(r.phases[0].t_end, 1.5, 1e-6);
}

TEST(Experiment, UnsupportedPlantAndModelPairIsRejectedWithTheField) {
  Scenario s = shipped("step");
  s.simulation.plant_configuration = "formation";
  try {
    (void)run_experiment(s, {});
    FAIL() << "expected a ValidationError";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("simulation.plant"), std::string::npos) << e.what();
  }
}

// --- the loop itself -------------------------------------------------------------

struct Loop {
  Scenario s = setpoint_run("step", 2.0);
  Plant plant = Plant::from_assembly(fr::configuration_by_name("single"), State13(s.initial_state));
  control::MpcController mpc;
  explicit Loop(const ClosedLoopOptions& o) : mpc(problems::build_nmpc_ocp(s)), loop(plant, o) { bind(); }
  Loop(const ClosedLoopOptions& o, const control::MpcOptions& mo)
      : mpc(problems::build_nmpc_ocp(s), mo), loop(plant, o) {
    bind();
  }
  void bind() {
    Eigen::VectorXd target = s.initial_state;
    target[1] += 0.3;
    mpc.set_setpoint(target);
    loop.bind({{"cobot1", &mpc, "cobot1", true, {"cobot1"}, 0}});
  }
  ClosedLoop loop;
};

std::vector<double> rpm_of(const Eigen::VectorXd& u) {
  std::vector<double> rpm;
  for (Eigen::Index i = 0; i < u.size(); ++i) rpm.push_back(fr::force_to_rpm(u[i], fr::space_cobot().lambda_rpm));
  return rpm;
}

/// Replays the loop's controls on a fresh plant, each applied `delay` after its
/// tick, and returns the largest difference to the states the loop measured.
double replay_difference(const Loop& l, double delay) {
  Plant plant = Plant::from_assembly(fr::configuration_by_name("single"), State13(l.s.initial_state));
  const double ts = l.loop.options().ts;
  double worst = 0.0;
  const std::vector<LoopRecord>& recs = l.loop.records();
  for (std::size_t k = 0; k < recs.size(); ++k) {
    worst = std::max(worst, (Eigen::VectorXd(plant.cluster_state(0)) - recs[k].x).cwiseAbs().maxCoeff());
    if (delay > 0.0) {
      EXPECT_TRUE(plant.advance(delay).ok());
    }
    plant.set_commands(rpm_of(recs[k].u));
    EXPECT_TRUE(plant.advance(ts - delay).ok());
  }
  return worst;
}

TEST(ClosedLoop, ZeroDelayRunIsTheOfflineSimulationOfItsControls) {
  ClosedLoopOptions o;
  o.delay = DelayMode::zero;
  Loop l(o);
  ASSERT_TRUE(l.loop.run_until(2.0).ok());
  ASSERT_EQ(l.loop.records().size(), 20u);
  for (const LoopRecord& r : l.loop.records()) EXPECT_EQ(r.delay_s, 0.0);
  EXPECT_LE(replay_difference(l, 0.0), 1e-12);
  // The loop moved: the replay is not trivially equal.
  EXPECT_GT((l.loop.records().back().x - l.loop.records().front().x).norm(), 0.01);
}

TEST(ClosedLoop, ConstantDelayHoldsThePreviousControlUntilItPasses) {
  ClosedLoopOptions o;
  o.delay = DelayMode::constant;
  o.delay_s = 0.03;
  Loop l(o);
  ASSERT_TRUE(l.loop.run_until(2.0).ok());
  for (const LoopRecord& r : l.loop.records()) EXPECT_EQ(r.delay_s, 0.03);
  EXPECT_LE(replay_difference(l, 0.03), 1e-12);
  // Applying the same controls without the delay flies elsewhere.
  EXPECT_GT(replay_difference(l, 0.0), 1e-6);
}

TEST(ClosedLoop, MeasuredDelayIsTheFeedbackWallTime) {
  Loop l(ClosedLoopOptions{});
  ASSERT_TRUE(l.loop.run_until(1.0).ok());
  for (const LoopRecord& r : l.loop.records()) {
    EXPECT_EQ(r.delay_s, r.step.feedback_s);
    EXPECT_GT(r.delay_s, 0.0);
  }
}

TEST(ClosedLoop, NoiseIsSeededAndOnlyInTheMeasurement) {
  ClosedLoopOptions o;
  o.delay = DelayMode::zero;
  o.noise = {0.01, 0.01, 0.01, 0.01};
  Loop a(o), b(o);
  o.seed = 7;
  Loop c(o);
  for (Loop* l : {&a, &b, &c}) ASSERT_TRUE(l->loop.run_until(1.0).ok());
  double same = 0.0, different = 0.0;
  for (std::size_t k = 0; k < a.loop.records().size(); ++k) {
    same = std::max(same, (a.loop.records()[k].u - b.loop.records()[k].u).norm());
    different = std::max(different, (a.loop.records()[k].u - c.loop.records()[k].u).norm());
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_GT(different, 0.0);
  // Records hold the true state: a zero-delay replay of the noisy loop still matches.
  EXPECT_LE(replay_difference(a, 0.0), 1e-12);
}

TEST(ClosedLoop, BadBindingsAndOptionsNameTheField) {
  ClosedLoopOptions o;
  o.delay = DelayMode::constant;
  o.delay_s = 0.2;
  Scenario s = shipped("step");
  Plant plant = Plant::from_assembly(fr::configuration_by_name("single"), State13(s.initial_state));
  try {
    ClosedLoop loop(plant, o);
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "delay_s");
  }
  ClosedLoop loop(plant, ClosedLoopOptions{});
  control::MpcController mpc{problems::build_nmpc_ocp(s)};
  try {
    loop.bind({{"c", &mpc, "nobody", true, {"cobot1"}, 0}});
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "controllers[0].measured_body");
  }
  try {
    loop.bind({{"c", &mpc, "cobot1", true, {"cobot1"}, 3}});
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "controllers[0].input_offset");
  }
}

// --- injected faults (issue 8) -----------------------------------------------------

Fault fault(Fault::Kind kind, double t0, double t1) {
  Fault f;
  f.kind = kind;
  f.t_start = t0;
  f.t_end = t1;
  return f;
}

struct FaultRun {
  std::vector<LoopRecord> records;
  core::Status status;
};

FaultRun fly_with(const std::vector<Fault>& faults, double deadline = 0.0) {
  ClosedLoopOptions o;
  o.delay = DelayMode::zero;
  o.deadline_s = deadline;
  o.faults = faults;
  // The controller's own deadline; the loop's copy times the fallback command.
  control::MpcOptions mo;
  mo.rti.feedback_deadline_s = deadline;
  Loop l(o, mo);
  FaultRun r;
  r.status = l.loop.run_until(3.0);
  r.records = l.loop.records();
  return r;
}

/// Ticks after the fault window until the controller is back on its QP solution.
/// Ticks from t_end until the first optimal control; nullopt when none comes.
std::optional<int> recovery_ticks(const std::vector<LoopRecord>& recs, double t_end) {
  for (std::size_t k = 0; k < recs.size(); ++k) {
    if (recs[k].t + 1e-9 < t_end) continue;
    if (recs[k].step.source == backends::rti::ControlSource::optimal) {
      int n = 0;
      for (std::size_t j = 0; j < k; ++j) n += recs[j].t + 1e-9 >= t_end;
      return n;
    }
  }
  return std::nullopt;
}

void expect_in_window(const FaultRun& r, double t0, double t1, core::StatusCode status,
                      backends::rti::ControlSource source, const char* fault) {
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  int inside = 0;
  for (const LoopRecord& rec : r.records) {
    ASSERT_TRUE(rec.u.allFinite()) << rec.t;  // never a silent NaN
    const bool in = rec.t + 1e-9 >= t0 && rec.t + 1e-9 < t1;
    if (!in) continue;
    ++inside;
    EXPECT_EQ(rec.step.status, status) << rec.t;
    EXPECT_EQ(rec.step.source, source) << rec.t;
    EXPECT_STREQ(rec.fault, fault);
  }
  EXPECT_EQ(inside, 3);
  const std::optional<int> ticks = recovery_ticks(r.records, t1);
  ASSERT_TRUE(ticks.has_value()) << "never recovered after the fault window";
  EXPECT_LE(*ticks, 1);
  EXPECT_LT(r.records.back().e_p, 0.1);
}

TEST(Faults, NanMeasurementFallsBackToTheShiftedSolution) {
  const FaultRun r = fly_with({fault(Fault::Kind::nan_measurement, 0.5, 0.8)});
  expect_in_window(r, 0.5, 0.8, core::StatusCode::nan_detected, backends::rti::ControlSource::shifted_previous,
                   "nan_measurement");
  for (const LoopRecord& rec : r.records) {
    if (rec.t + 1e-9 >= 0.5 && rec.t + 1e-9 < 0.8) {
      EXPECT_EQ(rec.step.nan_origin, core::NanOrigin::input);
    }
  }
}

TEST(Faults, FailingQpFallsBackToTheShiftedSolution) {
  const FaultRun r = fly_with({fault(Fault::Kind::qp_failure, 0.5, 0.8)});
  expect_in_window(r, 0.5, 0.8, core::StatusCode::qp_numerical_failure,
                   backends::rti::ControlSource::shifted_previous, "qp_failure");
}

TEST(Faults, StallPastTheDeadlineTimesOutAtTheDeadline) {
  Fault f = fault(Fault::Kind::deadline_overrun, 0.5, 0.8);
  f.stall_s = 0.05;
  const FaultRun r = fly_with({f}, 0.02);
  expect_in_window(r, 0.5, 0.8, core::StatusCode::timeout, backends::rti::ControlSource::shifted_previous,
                   "deadline_overrun");
  for (const LoopRecord& rec : r.records) {
    if (rec.t + 1e-9 >= 0.5 && rec.t + 1e-9 < 0.8) {
      EXPECT_EQ(rec.delay_s, 0.02);  // the fallback command is issued at the deadline
    }
  }
}

TEST(Faults, StallWithoutADeadlineDelaysTheCommandPastTheTick) {
  Fault f = fault(Fault::Kind::deadline_overrun, 0.5, 0.8);
  f.stall_s = 0.15;
  const FaultRun r = fly_with({f});
  ASSERT_TRUE(r.status.ok());
  int overruns = 0;
  for (const LoopRecord& rec : r.records) {
    if (rec.t + 1e-9 >= 0.5 && rec.t + 1e-9 < 0.8) {
      EXPECT_TRUE(rec.overrun);
      EXPECT_EQ(rec.delay_s, 0.1);
      EXPECT_EQ(rec.step.source, backends::rti::ControlSource::optimal);
      ++overruns;
    } else {
      EXPECT_FALSE(rec.overrun);
    }
  }
  EXPECT_EQ(overruns, 3);
  EXPECT_LT(r.records.back().e_p, 0.1);
}

TEST(Faults, StuckRotorIsFlownThroughAndChangesTheFlight) {
  Fault f = fault(Fault::Kind::rotor_stuck, 0.5, 1.5);
  f.vehicle = "cobot1";
  f.rotor = 0;
  const FaultRun r = fly_with({f});
  const FaultRun clean = fly_with({});
  ASSERT_TRUE(r.status.ok());
  int marked = 0;
  for (const LoopRecord& rec : r.records) marked += std::string(rec.fault) == "rotor_stuck";
  EXPECT_EQ(marked, 10);
  // The controller keeps solving (every step optimal) and the flight differs from the clean one.
  for (const LoopRecord& rec : r.records) EXPECT_EQ(rec.step.source, backends::rti::ControlSource::optimal);
  EXPECT_GT((r.records[15].x - clean.records[15].x).norm(), 1e-6);
  EXPECT_LT(r.records.back().e_p, 0.1);
}

TEST(Faults, IntegratorFailureIsRetriedInRestartedSubsteps) {
  const FaultRun r = fly_with({fault(Fault::Kind::integrator_failure, 0.5, 0.8)});
  const FaultRun clean = fly_with({});
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  int retried = 0;
  for (const LoopRecord& rec : r.records) {
    retried += rec.integrator_retries;
    if (rec.integrator_retries > 0) {
      EXPECT_STREQ(rec.fault, "integrator_failure");
    }
  }
  EXPECT_EQ(retried, 3);
  // The retried intervals fly the same motion to within the integrator's tolerance.
  EXPECT_LT((r.records.back().x - clean.records.back().x).norm(), 1e-5);
}

TEST(Faults, BadFaultsNameTheField) {
  ClosedLoopOptions o;
  o.faults = {fault(Fault::Kind::qp_failure, 1.0, 0.5)};
  EXPECT_THROW(o.validate(), core::ValidationError);
  o.faults = {fault(Fault::Kind::rotor_stuck, 0.0, 1.0)};
  try {
    o.validate();
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "faults[0]");
  }
}

TEST(Summary, StatisticsOfKnownValues) {
  const Stats s = stats_of({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.max, 4.0);
  EXPECT_DOUBLE_EQ(s.p50, 2.0);
  EXPECT_DOUBLE_EQ(s.p99, 4.0);
  EXPECT_DOUBLE_EQ(s.rms, std::sqrt(7.5));
}

}  // namespace
}  // namespace ocplab::control
