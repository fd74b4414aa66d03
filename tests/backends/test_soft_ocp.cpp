// Soft constraints at the OCP level: a backend that cannot price them refuses the
// OCP (rather than treating the rows as hard), rti, ipopt, altro and nlopt-slsqp price
// them, and a soft obstacle may hold the initial position inside its barrier while a
// hard one may not.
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

/// A backend that does not price soft constraints (the base class's default).
class HardOnly : public OcpSolver {
 public:
  [[nodiscard]] std::string id() const override { return "hard-only"; }

 protected:
  OcpResult do_solve(const core::Ocp&, const core::Trajectory&, const OcpResult*) override {
    ADD_FAILURE() << "a backend without soft constraints was asked to solve a soft OCP";
    return {};
  }
};

TEST(SoftOcp, BackendsThatCannotPriceThemRefuseAndTheOthersSolve) {
  const core::Ocp ocp = short_nmpc(core::SoftPenalty{1000.0, 100.0});
  core::Trajectory guess;
  guess.x = ocp.initial_state().replicate(1, ocp.horizon() + 1);
  guess.u = Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon());
  HardOnly hard_only;
  const OcpResult refused = hard_only.solve(ocp, guess);
  EXPECT_EQ(refused.summary.status.code, core::StatusCode::invalid_input);
  EXPECT_NE(refused.summary.status.message.find("soft constraints are priced by rti, ipopt, altro and nlopt-slsqp only"),
            std::string::npos)
      << refused.summary.status.message;
  // Far from the obstacle every backend's soft and hard problems have the same solution.
  const core::Ocp hard = short_nmpc(std::nullopt);
  for (const char* id : {"rti", "ipopt", "altro", "nlopt-slsqp"}) {
    SCOPED_TRACE(id);
    EXPECT_TRUE(make_solver(id)->handles_soft_constraints());
    const OcpResult s = make_solver(id)->solve(ocp, guess);
    ASSERT_TRUE(s.summary.status.ok()) << s.summary.status.message;
    const OcpResult h = make_solver(id)->solve(hard, guess);
    ASSERT_TRUE(h.summary.status.ok()) << h.summary.status.message;
    if (std::string(id) == "nlopt-slsqp") {
      // SLSQP stops on a relative cost change of 1e-10; the slacks change its path, and on this
      // flat problem states 7e-4 apart differ in cost by 2e-10: compare the costs.
      EXPECT_NEAR(s.summary.cost, h.summary.cost, 1e-8 * h.summary.cost);
    } else {
      EXPECT_LE((s.trajectory.x - h.trajectory.x).lpNorm<Eigen::Infinity>(), 1e-6);
    }
    EXPECT_LE(s.summary.max_slack, 1e-6);
  }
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
