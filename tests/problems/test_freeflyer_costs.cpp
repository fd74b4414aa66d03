#include "problems/freeflyer/costs.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"

namespace ocplab::problems::freeflyer {
namespace {

core::Ocp empty_ocp() {
  const RigidAssembly a = single_configuration();
  auto model = std::make_shared<FreeFlyerModel>(FreeFlyerModel::for_assembly(a));
  return core::Ocp(model, model->parameters(a), 5, 0.1);
}

/// The expected diagonal: each (rows, weight) block in turn.
Eigen::VectorXd blocks(const std::vector<std::pair<int, double>>& b) {
  int n = 0;
  for (const auto& [rows, w] : b) n += rows;
  Eigen::VectorXd out(n);
  int row = 0;
  for (const auto& [rows, w] : b) {
    out.segment(row, rows).setConstant(w);
    row += rows;
  }
  return out;
}

TEST(FreeFlyerCosts, NmpcCostWeighsPositionAttitudeErrorAndInput) {
  core::Ocp ocp = empty_ocp();
  const int nu = ocp.nu();
  add_nmpc_cost(ocp, 20.0, 8.0, 0.5, 50.0, 30.0);
  ASSERT_EQ(ocp.stage_costs().size(), 1u);
  ASSERT_EQ(ocp.terminal_costs().size(), 1u);
  const core::CostTerm& stage = ocp.stage_costs()[0];
  const core::CostTerm& terminal = ocp.terminal_costs()[0];
  EXPECT_EQ(stage.name, "nmpc_stage");
  EXPECT_EQ(terminal.name, "nmpc_terminal");
  EXPECT_EQ(stage.weights, blocks({{3, 20.0}, {3, 8.0}, {nu, 0.5}}));
  EXPECT_EQ(terminal.weights, blocks({{3, 50.0}, {3, 30.0}}));
  EXPECT_EQ(stage.residual->size(), 6 + nu);
  EXPECT_EQ(terminal.residual->size(), 6);
}

TEST(FreeFlyerCosts, LqrCostWeighsTheWholeStateAndScalesTheTerminal) {
  for (const core::AttitudeResidual attitude : {core::AttitudeResidual::raw, core::AttitudeResidual::dtheta}) {
    core::Ocp ocp = empty_ocp();
    const int nu = ocp.nu();
    const int nq = attitude == core::AttitudeResidual::raw ? 4 : 3;
    add_lqr_tracking_cost(ocp, 10.0, 5.0, 0.1, 10.0, attitude);
    ASSERT_EQ(ocp.stage_costs().size(), 1u);
    ASSERT_EQ(ocp.terminal_costs().size(), 1u);
    const core::CostTerm& stage = ocp.stage_costs()[0];
    const core::CostTerm& terminal = ocp.terminal_costs()[0];
    EXPECT_EQ(stage.name, "lqr_stage");
    EXPECT_EQ(terminal.name, "lqr_terminal");
    EXPECT_EQ(stage.weights, blocks({{3, 10.0}, {3, 10.0}, {nq, 5.0}, {3, 5.0}, {nu, 0.1}}));
    EXPECT_EQ(terminal.weights, blocks({{3, 100.0}, {3, 100.0}, {nq, 50.0}, {3, 50.0}}));
  }
}

TEST(FreeFlyerCosts, RawLqrResidualIsTheStateAndInputDifference) {
  core::Ocp ocp = empty_ocp();
  const int nx = ocp.nx(), nu = ocp.nu();
  add_lqr_tracking_cost(ocp, 1.0, 1.0, 1.0, 1.0, core::AttitudeResidual::raw);
  const Eigen::VectorXd x = Eigen::VectorXd::LinSpaced(nx, 0.1, 1.3);
  const Eigen::VectorXd u = Eigen::VectorXd::LinSpaced(nu, -1.0, 1.0);
  Eigen::VectorXd ref(nx + nu);
  ref << Eigen::VectorXd::LinSpaced(nx, 1.0, -1.0), Eigen::VectorXd::Constant(nu, 0.25);
  Eigen::VectorXd r(nx + nu);
  ocp.stage_costs()[0].residual->evaluate(x, u, std::span<const double>(ref.data(), ref.size()), r);
  Eigen::VectorXd expected(nx + nu);
  expected << x - ref.head(nx), u - ref.tail(nu);
  EXPECT_LT((r - expected).norm(), 1e-15);
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
