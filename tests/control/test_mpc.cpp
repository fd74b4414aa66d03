// The MpcController: the waypoint step of Fig. 6.4 flown on the CVODE plant,
// plan tracking, model switches by parameters and by dimensions.
#include <gtest/gtest.h>

#include <filesystem>
#include <limits>

#include "backends/qp/qp_json.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "control/mpc_controller.hpp"
#include "core/attitude_error.hpp"
#include "integrators/rk4.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/vehicle.hpp"
#include "problems/scenario.hpp"
#include "sim/plant.hpp"
#include "tests/support/allocation_counter.hpp"

namespace ocplab::control {
using namespace backends::rti;  // the RTI-SQP under the controller
namespace {

namespace fr = problems::freeflyer;

problems::Scenario scenario(const std::string& name) {
  return problems::load_scenario(problems::resolve_scenario(name));
}

std::vector<double> to_rpm(const Eigen::VectorXd& force) {
  std::vector<double> rpm(static_cast<std::size_t>(force.size()));
  for (Eigen::Index i = 0; i < force.size(); ++i)
    rpm[static_cast<std::size_t>(i)] = fr::force_to_rpm(force[i], fr::space_cobot().lambda_rpm);
  return rpm;
}

TEST(MpcController, WaypointStepOnTheCvodePlantConverges) {
  const problems::Scenario s = scenario("step");
  MpcController mpc(problems::build_nmpc_ocp(s));
  const Eigen::VectorXd x0 = s.initial_state;
  Eigen::VectorXd ref = x0;
  ref[1] += 1.0;  // Fig. 6.4: 1 m along y
  mpc.set_setpoint(ref);
  sim::Plant plant = sim::Plant::from_assembly(fr::configuration_by_name("single"), x0);
  mpc.initialize(x0);
  Eigen::VectorXd u(mpc.nu());
  const double ts = s.controller.ts;
  double att_max_late = 0.0;
  for (int i = 0; i < 200; ++i) {
    const double t = i * ts;
    mpc.prepare(t);
    const Eigen::VectorXd x = plant.cluster_state(0);
    const MpcStep& st = mpc.feedback(t, x, u);
    ASSERT_EQ(st.status, core::StatusCode::success) << i << ": " << st.message;
    ASSERT_EQ(st.source, ControlSource::optimal);
    plant.set_commands(to_rpm(u));
    ASSERT_TRUE(plant.advance(ts).ok());
    mpc.shift();
    if (i >= 150) {
      const Eigen::Vector4d q = x.segment<4>(6);
      att_max_late = std::max(att_max_late, 2.0 * std::acos(std::min(1.0, std::abs(q[0]))));
    }
  }
  const Eigen::VectorXd x = plant.cluster_state(0);
  EXPECT_LT((x.head<3>() - ref.head<3>()).norm(), 0.02);
  EXPECT_LT(x.segment<3>(3).norm(), 0.01);
  EXPECT_LT(att_max_late, 0.01);
}

TEST(MpcController, FormationWaypointStepOnTheCvodePlantConverges) {
  // The joint formation model (12 inputs) flown on the plant's rigid cluster
  // of two vehicles and the payload; the set point 1 m along y, inside the
  // scenario's bounds (it starts on p_x <= 0).
  const problems::Scenario s = scenario("formation_transport");
  MpcController mpc(problems::build_nmpc_ocp(s));
  const Eigen::VectorXd x0 = s.initial_state;
  Eigen::VectorXd ref = x0;
  ref[1] += 1.0;
  mpc.set_setpoint(ref);
  sim::Plant plant = sim::Plant::from_assembly(fr::configuration_by_name("formation"), x0);
  ASSERT_EQ(plant.num_inputs(), 12);
  mpc.initialize(x0);
  Eigen::VectorXd u(mpc.nu());
  const double ts = s.controller.ts;
  int optimal = 0;
  for (int i = 0; i < 250; ++i) {
    const double t = i * ts;
    mpc.prepare(t);
    const MpcStep& st = mpc.feedback(t, plant.cluster_state(0), u);
    ASSERT_TRUE(u.allFinite()) << i;
    optimal += st.source == ControlSource::optimal;
    plant.set_commands(to_rpm(u));
    ASSERT_TRUE(plant.advance(ts).ok());
    mpc.shift();
  }
  EXPECT_EQ(optimal, 250);
  const Eigen::VectorXd x = plant.cluster_state(0);
  EXPECT_LT((x.head<3>() - ref.head<3>()).norm(), 0.02);
  EXPECT_LT(x.segment<3>(3).norm(), 0.01);
}

TEST(MpcController, SamplesThePlanAtTheStageTimes) {
  const problems::Scenario s = scenario("step");
  MpcController mpc(problems::build_nmpc_ocp(s));
  core::Trajectory plan;
  const int m = 11;
  plan.t.resize(m);
  plan.x = Eigen::MatrixXd::Zero(13, m);
  plan.u = Eigen::MatrixXd::Zero(6, m - 1);
  for (int i = 0; i < m; ++i) {
    plan.t[static_cast<std::size_t>(i)] = 0.5 * i;
    plan.x(1, i) = 0.1 * i;  // y = 0.2 t
    plan.x(6, i) = 1.0;
  }
  for (int i = 0; i < m - 1; ++i) plan.u(0, i) = i;  // input i over [0.5 i, 0.5 (i + 1))
  mpc.set_reference(plan);
  mpc.initialize(plan.x.col(0));
  mpc.prepare(0.0);
  {
    testing::AllocationScope scope;
    mpc.prepare(0.3);
    if (testing::allocation_counting_available()) {
      EXPECT_EQ(scope.count(), 0);
    }
  }
  for (int k = 0; k <= mpc.ocp().horizon(); ++k) {
    const double t = std::min(0.3 + mpc.ocp().time_at(k), 5.0);
    EXPECT_NEAR(mpc.ocp().state_reference(k)[1], 0.2 * t, 1e-12) << k;
    if (k < mpc.ocp().horizon()) {
      EXPECT_EQ(mpc.ocp().input_reference(k)[0], std::min(std::floor(t / 0.5 + 1e-12), 9.0)) << k;
    }
  }
}

TEST(MpcController, ASampleRoundedNextToAKnotHoldsThatKnotsInput) {
  // Clock sums (0.1 + 0.2 = 0.30000000000000004) and plan times read from text land
  // a rounding error before or after a knot: the held input is the knot's either way.
  const problems::Scenario s = scenario("step");
  MpcController mpc(problems::build_nmpc_ocp(s));
  core::Trajectory plan;
  const int m = 6;
  plan.x = Eigen::MatrixXd::Zero(13, m);
  plan.x.row(6).setOnes();
  plan.u = Eigen::MatrixXd::Zero(6, m - 1);
  for (int i = 0; i < m; ++i) plan.t.push_back(0.1 * i);
  for (int i = 0; i < m - 1; ++i) plan.u(0, i) = i;
  mpc.set_reference(plan);
  mpc.initialize(plan.x.col(0));
  for (const double t : {0.3, 0.1 + 0.2, 0.3 - 1e-13, 0.3 + 1e-13}) {
    mpc.prepare(t);
    EXPECT_EQ(mpc.ocp().input_reference(0)[0], 3.0) << t;
    EXPECT_EQ(mpc.ocp().input_reference(1)[0], 4.0) << t;
  }
  mpc.prepare(0.3 - 1e-6);  // clearly before the knot: the previous interval
  EXPECT_EQ(mpc.ocp().input_reference(0)[0], 2.0);
}

TEST(MpcController, ParameterSwitchKeepsTheWorkspace) {
  const problems::Scenario single = scenario("step");
  const problems::Scenario payload = scenario("step_payload");
  ASSERT_EQ(single.model.model->nu(), payload.model.model->nu());
  MpcController mpc(problems::build_nmpc_ocp(single));
  const Eigen::VectorXd x0 = single.initial_state;
  mpc.set_setpoint(x0);
  mpc.initialize(x0);
  Eigen::VectorXd u(mpc.nu());
  mpc.prepare(0.0);
  mpc.feedback(0.0, x0, u);
  mpc.shift();
  const Eigen::MatrixXd b_single = mpc.solver().qp().B[0];
  mpc.set_parameters(payload.model.parameters);
  testing::AllocationScope scope;
  mpc.prepare(0.1);
  const MpcStep& st = mpc.feedback(0.1, x0, u);
  if (testing::allocation_counting_available()) {
    EXPECT_EQ(scope.count(), 0);
  }
  EXPECT_EQ(st.status, core::StatusCode::success);
  // The heavier assembly responds less to the same forces.
  EXPECT_LT(mpc.solver().qp().B[0].norm(), b_single.norm());
}

TEST(MpcController, DimensionSwitchRebuildsOnce) {
  const problems::Scenario single = scenario("step");
  const problems::Scenario formation = scenario("formation_transport");
  MpcController mpc(problems::build_nmpc_ocp(single));
  mpc.set_setpoint(single.initial_state);
  mpc.initialize(single.initial_state);
  EXPECT_EQ(mpc.nu(), 6);
  mpc.set_problem(problems::build_nmpc_ocp(formation));
  EXPECT_EQ(mpc.nu(), 12);
  mpc.set_setpoint(formation.initial_state);
  mpc.initialize(formation.initial_state);
  Eigen::VectorXd u(12);
  mpc.prepare(0.0);
  EXPECT_EQ(mpc.feedback(0.0, formation.initial_state, u).status, core::StatusCode::success);
  EXPECT_TRUE(u.allFinite());
}

TEST(MpcController, QpDumpReplaysWithTheSameSolution) {
  const problems::Scenario s = scenario("step");
  MpcController mpc(problems::build_nmpc_ocp(s));
  Eigen::VectorXd ref = s.initial_state;
  ref[1] += 1.0;
  mpc.set_setpoint(ref);
  mpc.initialize(s.initial_state);
  Eigen::VectorXd u(6);
  mpc.prepare(0.0);
  mpc.feedback(0.0, s.initial_state, u);
  const std::string path = (std::filesystem::temp_directory_path() / "ocplab_test_qp_dump.json").string();
  mpc.write_qp(path);
  const qp::OcpQp replay = qp::read_qp_json(path);
  std::filesystem::remove(path);
  qp::StructuredIpm ipm;
  ipm.setup(replay.dims);
  qp::OcpQpSolution sol(replay.dims);
  ASSERT_EQ(ipm.solve(replay, sol).status, core::StatusCode::success);
  EXPECT_LT((sol.u[0] - mpc.solver().qp_solution().u[0]).lpNorm<Eigen::Infinity>(), 1e-6);
}

/// Flies `ticks` control steps on the RK4 model of the controller's own OCP;
/// returns the controls applied, column by column.
Eigen::MatrixXd fly_on_model(MpcController& mpc, Eigen::VectorXd x, int ticks, double ts) {
  integrators::Rk4 rk4(mpc.ocp().model());
  Eigen::MatrixXd applied(mpc.nu(), ticks);
  Eigen::VectorXd u(mpc.nu()), next(mpc.nx());
  for (int i = 0; i < ticks; ++i) {
    mpc.prepare(i * ts);
    const MpcStep& st = mpc.feedback(i * ts, x, u);
    EXPECT_TRUE(st.status == core::StatusCode::success || st.status == core::StatusCode::acceptable)
        << "tick " << i << ": " << core::to_string(st.status) << " " << st.message;
    EXPECT_EQ(st.source, ControlSource::optimal) << "tick " << i;
    applied.col(i) = u;
    rk4.step(x, u, mpc.ocp().parameters(), ts, next);
    x = next;
    mpc.shift();
  }
  return applied;
}

TEST(MpcController, IteratedSchemesSolveTheSameOcp) {
  // The SQP iterated to convergence, Ipopt and SLSQP (condensed) at every tick
  // solve the same OCP at the same state: the same controls, tick after tick.
  const problems::Scenario s = scenario("step");
  Eigen::VectorXd ref = s.initial_state;
  ref[1] += 0.3;
  const int ticks = 15;
  Eigen::MatrixXd reference;
  for (const std::string scheme : {"sqp", "ipopt", "nlopt-slsqp"}) {
    MpcOptions o;
    set_scheme(o, scheme);
    MpcController mpc(problems::build_nmpc_ocp(s), o);
    mpc.set_setpoint(ref);
    mpc.initialize(s.initial_state);
    const Eigen::MatrixXd u = fly_on_model(mpc, s.initial_state, ticks, s.controller.ts);
    ASSERT_TRUE(u.allFinite()) << scheme;
    if (reference.size() == 0) {
      reference = u;
      EXPECT_GT(reference.cwiseAbs().maxCoeff(), 0.01);  // the step needs real thrust
    } else {
      EXPECT_LT((u - reference).cwiseAbs().maxCoeff(), 1e-4 * reference.cwiseAbs().maxCoeff()) << scheme;
    }
  }
  EXPECT_THROW(
      {
        MpcOptions o;
        set_scheme(o, "snopt");
      },
      core::ValidationError);
}

TEST(MpcController, IteratedSchemesFallBackToTheShiftedPreviousSolution) {
  const problems::Scenario s = scenario("step");
  Eigen::VectorXd ref = s.initial_state;
  ref[1] += 0.3;
  const double ts = s.controller.ts;
  Eigen::VectorXd u(6);
  {  // sqp: a failing solve keeps the previous solution, shifted.
    MpcOptions o;
    set_scheme(o, "sqp");
    MpcController mpc(problems::build_nmpc_ocp(s), o);
    mpc.set_setpoint(ref);
    mpc.initialize(s.initial_state);
    mpc.prepare(0.0);
    ASSERT_EQ(mpc.feedback(0.0, s.initial_state, u).status, core::StatusCode::success);
    const Eigen::VectorXd second = mpc.solver().inputs().col(1);
    mpc.shift();
    mpc.inject_fault({true, 0.0});
    mpc.prepare(ts);
    const MpcStep& st = mpc.feedback(ts, s.initial_state, u);
    EXPECT_EQ(st.status, core::StatusCode::qp_numerical_failure);
    EXPECT_EQ(st.source, ControlSource::shifted_previous);
    EXPECT_EQ(u, second);
    // A non-finite state.
    mpc.shift();
    Eigen::VectorXd bad = s.initial_state;
    bad[0] = std::numeric_limits<double>::quiet_NaN();
    mpc.prepare(2 * ts);
    const MpcStep& nan = mpc.feedback(2 * ts, bad, u);
    EXPECT_EQ(nan.status, core::StatusCode::nan_detected);
    EXPECT_EQ(nan.source, ControlSource::shifted_previous);
    EXPECT_TRUE(u.allFinite());
    // The next good step solves again.
    mpc.shift();
    mpc.prepare(3 * ts);
    EXPECT_EQ(mpc.feedback(3 * ts, s.initial_state, u).status, core::StatusCode::success);
  }
  {  // ipopt past its deadline (its wall-time limit): timeout, the shifted previous solution.
    MpcOptions o;
    set_scheme(o, "ipopt");
    o.rti.feedback_deadline_s = 1e-7;
    MpcController mpc(problems::build_nmpc_ocp(s), o);
    mpc.set_setpoint(ref);
    mpc.initialize(s.initial_state);
    mpc.prepare(0.0);
    const MpcStep& st = mpc.feedback(0.0, s.initial_state, u);
    EXPECT_EQ(st.status, core::StatusCode::timeout) << st.message;
    EXPECT_EQ(st.source, ControlSource::shifted_previous);
    EXPECT_TRUE(u.allFinite());
  }
  {  // sqp cannot honour a deadline: refused when built.
    MpcOptions o;
    set_scheme(o, "sqp");
    o.rti.feedback_deadline_s = 0.01;
    try {
      MpcController mpc(problems::build_nmpc_ocp(s), o);
      ADD_FAILURE() << "sqp with a deadline accepted";
    } catch (const core::ValidationError& e) {
      EXPECT_EQ(e.field(), "controller.deadline_s");
    }
  }
}

}  // namespace
}  // namespace ocplab::control
