// Soft constraints at the OCP level: the backends that cannot price them refuse the
// OCP (rather than treating the rows as hard), rti prices them, and a soft
// obstacle may hold the initial position inside its barrier while a hard one may not.
#include <gtest/gtest.h>

#include "backends/solver.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::backends {
namespace {

core::Ocp short_nmpc(std::optional<core::SoftPenalty> soft) {
  problems::Scenario s = problems::load_scenario(problems::resolve_scenario("obstacle"));
  s.controller.soft_obstacles = soft;
  s.controller.N = 10;
  return problems::build_nmpc_ocp(s);
}

TEST(SoftOcp, BackendsThatCannotPriceThemRefuseAndRtiSolves) {
  const core::Ocp ocp = short_nmpc(core::SoftPenalty{1000.0, 100.0});
  core::Trajectory guess;
  guess.x = ocp.initial_state().replicate(1, ocp.horizon() + 1);
  guess.u = Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon());
  for (const char* id : {"ipopt", "altro", "nlopt-slsqp"}) {
    const OcpResult r = make_solver(id)->solve(ocp, guess);
    EXPECT_EQ(r.summary.status.code, core::StatusCode::invalid_input) << id;
    EXPECT_NE(r.summary.status.message.find("soft constraints are priced by rti and sqp only"), std::string::npos)
        << id << ": " << r.summary.status.message;
  }
  const OcpResult rti = make_solver("rti")->solve(ocp, guess);
  EXPECT_TRUE(rti.summary.status.ok()) << rti.summary.status.message;
  // Far from the obstacle the soft and the hard problem have the same solution.
  const core::Ocp hard = short_nmpc(std::nullopt);
  const OcpResult h = make_solver("rti")->solve(hard, guess);
  ASSERT_TRUE(h.summary.status.ok()) << h.summary.status.message;
  EXPECT_LE((rti.trajectory.x - h.trajectory.x).lpNorm<Eigen::Infinity>(), 1e-6);
}

TEST(SoftOcp, OnlyASoftObstacleMayHoldTheStart) {
  core::Ocp soft = short_nmpc(core::SoftPenalty{10.0, 0.0});
  core::Ocp hard = short_nmpc(std::nullopt);
  Eigen::VectorXd x0 = soft.initial_state();
  x0[1] = 3.2;  // 1.8 m from the center: inside the 2 m barrier
  soft.set_initial_state(x0);
  hard.set_initial_state(x0);
  EXPECT_NO_THROW(soft.validate());
  EXPECT_THROW(hard.validate(), core::ValidationError);
  EXPECT_THROW(hard.set_state_bounds_soft(core::SoftPenalty{-1.0, 0.0}), core::ValidationError);
}

}  // namespace
}  // namespace ocplab::backends
