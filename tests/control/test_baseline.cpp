// The baseline controllers (control/baseline.hpp): the LQR gain against hand and
// iterated solutions, the allocation rule, each baseline holding hover and tracking a
// step on the plant, bad gains and unsupported families rejected with the field named.
#include "control/baseline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "control/experiment.hpp"
#include "control/mpc_controller.hpp"
#include "control/sweep.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

Scenario shipped(const std::string& name) { return problems::load_scenario(problems::resolve_scenario(name)); }

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "";
}

TEST(Baseline, LqrGainOfAScalarSystemSolvedByHand) {
  // x+ = a x + b u, cost q x^2 + r u^2: P solves b^2 P^2 + (r - a^2 r - q b^2) P - q r = 0.
  const double a = 1.2, b = 0.5, q = 2.0, r = 0.3;
  const double c1 = r - a * a * r - q * b * b;
  const double P = (-c1 + std::sqrt(c1 * c1 + 4.0 * b * b * q * r)) / (2.0 * b * b);
  const double K = a * b * P / (r + b * b * P);
  Eigen::MatrixXd p;
  const Eigen::MatrixXd k = dlqr(Eigen::MatrixXd::Constant(1, 1, a), Eigen::MatrixXd::Constant(1, 1, b),
                                 Eigen::MatrixXd::Constant(1, 1, q), Eigen::MatrixXd::Constant(1, 1, r), "lqr", &p);
  EXPECT_NEAR(p(0, 0), P, 1e-10 * P);
  EXPECT_NEAR(k(0, 0), K, 1e-10 * K);
  EXPECT_LT(std::abs(a - b * K), 1.0);
}

TEST(Baseline, LqrGainEqualsTheIteratedRiccatiRecursion) {
  // The ZOH double integrator of the free-flyer's axes, two inputs on one axis pair.
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(4, 4), B = Eigen::MatrixXd::Zero(4, 2);
  A(0, 1) = 1.0;
  A(2, 3) = 1.0;
  B(1, 0) = 0.2;
  B(1, 1) = -0.1;
  B(3, 1) = 0.5;
  Eigen::MatrixXd Ad, Bd;
  zoh_discretize(A, B, 0.1, Ad, Bd);
  // Exact ZOH of a double integrator: [1 ts; 0 1] and [ts^2/2; ts] b.
  EXPECT_NEAR(Ad(0, 1), 0.1, 1e-15);
  EXPECT_NEAR(Bd(0, 0), 0.005 * 0.2, 1e-15);
  EXPECT_NEAR(Bd(1, 0), 0.1 * 0.2, 1e-15);
  const Eigen::Vector4d qd(100.0, 10.0, 50.0, 1.0);
  const Eigen::MatrixXd Q = qd.asDiagonal(), R = Eigen::Matrix2d::Identity();
  Eigen::MatrixXd P = Q;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::MatrixXd S = R + Bd.transpose() * P * Bd;
    P = Q + Ad.transpose() * P * Ad - Ad.transpose() * P * Bd * S.ldlt().solve(Bd.transpose() * P * Ad);
  }
  const Eigen::MatrixXd K_iter = (R + Bd.transpose() * P * Bd).ldlt().solve(Bd.transpose() * P * Ad);
  Eigen::MatrixXd P_sda;
  const Eigen::MatrixXd K = dlqr(Ad, Bd, Q, R, "lqr", &P_sda);
  EXPECT_LT((K - K_iter).norm(), 1e-8 * K_iter.norm());
  EXPECT_LT((P_sda - P).norm(), 1e-8 * P.norm());
}

TEST(Baseline, LqrRejectsAnUnstabilizablePair) {
  // The second state is unstable and no input reaches it.
  Eigen::Matrix2d A;
  A << 0.9, 0.0, 0.0, 1.5;
  const Eigen::MatrixXd B = Eigen::Vector2d(1.0, 0.0);
  const std::string what = error_of([&] {
    (void)dlqr(A, B, Eigen::Matrix2d::Identity(), Eigen::MatrixXd::Identity(1, 1), "controller.lqr");
  });
  EXPECT_NE(what.find("controller.lqr"), std::string::npos) << what;
}

TEST(Baseline, AllocationKeepsTheMomentAndScalesTheForce) {
  // Six rotors, B = I: the wrench is the rotor forces themselves.
  const Eigen::MatrixXd pinv = Eigen::MatrixXd::Identity(6, 6);
  const Eigen::VectorXd lo = Eigen::VectorXd::Constant(6, -1.0), hi = Eigen::VectorXd::Constant(6, 1.0);
  Eigen::Matrix<double, 6, 1> w;
  w << 4.0, -2.0, 0.0, 0.5, -0.25, 0.0;
  Eigen::VectorXd u(6);
  const Allocation a = allocate(pinv, w, lo, hi, u);
  EXPECT_DOUBLE_EQ(a.moment_scale, 1.0);
  EXPECT_DOUBLE_EQ(a.force_scale, 0.25);  // 4 -> 1: the force's direction kept
  EXPECT_DOUBLE_EQ(u[0], 1.0);
  EXPECT_DOUBLE_EQ(u[1], -0.5);
  EXPECT_DOUBLE_EQ(u[3], 0.5);
  EXPECT_TRUE(a.saturated());
  // A shared rotor: the moment takes its share first.
  Eigen::MatrixXd mixed = Eigen::MatrixXd::Identity(6, 6);
  mixed(0, 3) = 1.0;  // rotor 0 also serves M_x
  w << 0.8, 0.0, 0.0, 0.6, 0.0, 0.0;
  const Allocation b = allocate(mixed, w, lo, hi, u);
  EXPECT_DOUBLE_EQ(b.moment_scale, 1.0);
  EXPECT_NEAR(b.force_scale, 0.5, 1e-15);  // 0.6 + 0.8 a <= 1
  EXPECT_LE(u.maxCoeff(), 1.0 + 1e-15);
}

/// A baseline flight of waypoint_step (single Space CoBot, the plant with drag and
/// motor lag) toward `target` from the initial state moved by `error`.
ExperimentResult fly(const std::string& scheme, const Eigen::Vector3d& target, const Eigen::VectorXd& error, double duration) {
  Scenario s = shipped("waypoint_step");
  s = apply_overrides(s, {{"controller.scheme", scheme}});
  s.simulation.duration = duration;
  s.simulation.waypoints.front().state.head<3>() = target;
  ExperimentOptions o;
  o.perturbation.initial_error = error;
  return run_experiment(s, {}, o);
}

TEST(Baseline, EachHoldsHoverOnThePlant) {
  Eigen::VectorXd error = Eigen::VectorXd::Zero(12);
  error << 0.05, -0.03, 0.02, 0.01, 0.0, -0.01, 0.1, -0.05, 0.08, 0.02, 0.0, -0.02;
  for (const char* scheme : {"pid", "geometric", "lqr"}) {
    SCOPED_TRACE(scheme);
    const ExperimentResult r = fly(scheme, Eigen::Vector3d(0, 0, 5), error, 20.0);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    double p_max = 0.0;
    for (const LoopRecord& rec : r.records) {
      ASSERT_TRUE(rec.u.allFinite());
      p_max = std::max(p_max, rec.e_p);
    }
    // Back on the hover point within 20 s, never far from it.
    EXPECT_LT(r.records.back().e_p, 1e-3);
    EXPECT_LT(r.records.back().e_att, 1e-3);
    EXPECT_LT(p_max, 0.1);
    EXPECT_GT(r.summary.shaft_energy_J, 0.0);
  }
}

TEST(Baseline, EachTracksAStepOnThePlant) {
  // waypoint_step's 1 m set-point step along y (Fig. 6.4): the motors saturate at first.
  for (const char* scheme : {"pid", "geometric", "lqr"}) {
    SCOPED_TRACE(scheme);
    const ExperimentResult r = fly(scheme, Eigen::Vector3d(0, 1, 5), Eigen::VectorXd(), 20.0);
    ASSERT_TRUE(r.status.ok()) << r.status.message;
    double y_max = 0.0, off_axis = 0.0;
    for (const LoopRecord& rec : r.records) {
      y_max = std::max(y_max, rec.x[1]);
      off_axis = std::max({off_axis, std::abs(rec.x[0]), std::abs(rec.x[2] - 5.0)});
    }
    EXPECT_LT(r.records.back().e_p, 5e-3);      // settled on the new set point
    EXPECT_LT(y_max, 1.1);                      // overshoot below 10 %
    EXPECT_LT(off_axis, 0.02);                  // stayed on the line
    EXPECT_LT(r.records.back().e_att, 5e-3);
    // Microseconds per tick, not milliseconds (the median: robust to a page fault).
    EXPECT_LT(r.summary.feedback.p50, 1e-4);
  }
}

TEST(Baseline, BadGainsAreRejectedWithTheFieldNamed) {
  const Scenario s = shipped("waypoint_step");
  for (const auto& [key, value] : {std::pair{"controller.pid.kp", "-1"}, std::pair{"controller.geometric.kr", "0"},
                                   std::pair{"controller.lqr.r", "0"}, std::pair{"controller.pid.ki", "nan"},
                                   std::pair{"controller.lqr.q_v", "-2"}}) {
    SCOPED_TRACE(key);
    const std::string what = error_of([&] { (void)apply_overrides(s, {{key, value}}); });
    EXPECT_NE(what.find(std::string(key).substr(std::string("controller.").size())), std::string::npos) << what;
  }
  const std::string unknown = error_of([&] { (void)apply_overrides(s, {{"controller.pid.kq", "1"}}); });
  EXPECT_NE(unknown.find("kq"), std::string::npos) << unknown;
}

TEST(Baseline, AnUnsupportedFamilyIsRejected) {
  const Scenario cartpole = shipped("cartpole_swingup");
  for (const char* scheme : {"pid", "geometric", "lqr"}) {
    const std::string what = error_of([&] { (void)apply_overrides(cartpole, {{"controller.scheme", scheme}}); });
    EXPECT_NE(what.find("controller.scheme"), std::string::npos) << what;
  }
  // The controller itself refuses a model that is not the free-flyer's.
  MpcOptions o;
  set_scheme(o, "lqr");
  const std::string what = error_of([&] { MpcController mpc(problems::build_nmpc_ocp(cartpole), o); });
  EXPECT_NE(what.find("controller.scheme"), std::string::npos) << what;
}

TEST(Baseline, FliesEveryPhaseOfTheFormationWithTheGrasp) {
  // formation_payload: the pair approach (two single-vehicle controllers), the grasp, then
  // formation_transport's distributed formation (each vehicle the joint 12-input law, its own
  // half applied) -- the transport phase flies the first phase's scheme, not its file's rti.
  // As Experiment.FormationApproachGraspAndTransport: plans that hold the pickup pose for 2 s.
  Scenario s = apply_overrides(shipped("formation_payload"), {{"controller.scheme", "lqr"}});
  for (int i = 0; i < 3; ++i) s.goal_state[i] = s.initial_state[i];
  const auto planner = [](const Scenario& sc) {
    Eigen::VectorXd x = sc.initial_state;
    if (sc.name == "formation_transport") x.head<3>() << 0.0, 0.0, 5.0;
    backends::OcpResult plan;
    const int knots = static_cast<int>(std::lround(2.0 / sc.dt)) + 1;
    plan.trajectory.x = x.replicate(1, knots);
    plan.trajectory.u = Eigen::MatrixXd::Zero(sc.model.model->nu(), knots - 1);
    for (int k = 0; k < knots; ++k) plan.trajectory.t.push_back(k * sc.dt);
    return plan;
  };
  const ExperimentResult r = run_experiment(s, planner);
  ASSERT_TRUE(r.status.ok()) << r.status.message;
  ASSERT_EQ(r.phases.size(), 2u);
  EXPECT_GE(r.grasp.t, 0.0);
  int transport = 0;
  for (std::size_t i = 0; i < r.records.size(); ++i) {
    if (r.record_phase[i] != 1) continue;
    ++transport;
    EXPECT_TRUE(std::isnan(r.records[i].step.kkt));  // no QP: the baseline, not the NMPC (whose KKT is a number)
    EXPECT_LT(r.records[i].e_p, 0.1);
  }
  EXPECT_GT(transport, 10);
}

TEST(Baseline, RoundTripsThroughTheScenarioWriter) {
  Scenario s = apply_overrides(shipped("waypoint_step"), {{"controller.scheme", "geometric"}, {"controller.geometric.kx", "0.5"}});
  const Scenario back = problems::load_scenario_from_string(problems::scenario_yaml(s), "back");
  EXPECT_EQ(back.controller.scheme, "geometric");
  EXPECT_DOUBLE_EQ(back.controller.baseline.geo_kx, 0.5);
  EXPECT_DOUBLE_EQ(back.controller.baseline.pid_kp, s.controller.baseline.pid_kp);
}

}  // namespace
}  // namespace ocplab::control
