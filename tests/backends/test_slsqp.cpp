// NLopt's SLSQP: over a small NLP with a known solution, and as the
// "nlopt-slsqp" OCP backend on the condensed free-flyer step against Ipopt.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

#include "tests/support/step_bounds.hpp"
#include "backends/nlopt/slsqp.hpp"
#include "backends/solver.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/costs.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "problems/freeflyer/vehicle.hpp"

namespace ocplab::backends {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// minimize (z0 - 1)^2 + (z1 - 2)^2  s.t.  z0 + z1 <= 2,  z0 - z1 = -1,  z0 >= -5.
/// On the line z1 = z0 + 1 the free minimum z0 = 1 violates the inequality, so
/// the answer is z = (0.5, 1.5), f = 0.5.  `fail_after` makes objective() fail
/// from that call on (-1: never).
class TinyNlp : public core::Nlp {
 public:
  explicit TinyNlp(int fail_after = -1) : fail_after_(fail_after) {
    jac_.add(0, 0);
    jac_.add(0, 1);
    jac_.add(1, 0);
    jac_.add(1, 1);
  }
  [[nodiscard]] int num_variables() const override { return 2; }
  [[nodiscard]] int num_constraints() const override { return 2; }
  void bounds(std::span<double> zl, std::span<double> zu, std::span<double> gl, std::span<double> gu) const override {
    zl[0] = -5.0;
    zl[1] = -kInf;
    zu[0] = zu[1] = kInf;
    gl[0] = -kInf;
    gu[0] = 2.0;
    gl[1] = gu[1] = -1.0;
  }
  void initial_guess(std::span<double> z) const override {
    z[0] = 3.0;
    z[1] = -2.0;
  }
  bool objective(std::span<const double> z, double& f) override {
    if (fail_after_ >= 0 && calls_++ >= fail_after_) return false;
    f = (z[0] - 1) * (z[0] - 1) + (z[1] - 2) * (z[1] - 2);
    return true;
  }
  bool gradient(std::span<const double> z, std::span<double> g) override {
    g[0] = 2 * (z[0] - 1);
    g[1] = 2 * (z[1] - 2);
    return true;
  }
  bool constraints(std::span<const double> z, std::span<double> g) override {
    g[0] = z[0] + z[1];
    g[1] = z[0] - z[1];
    return true;
  }
  [[nodiscard]] const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> /*z*/, std::span<double> v) override {
    v[0] = 1;
    v[1] = 1;
    v[2] = 1;
    v[3] = -1;
    return true;
  }

 private:
  core::SparsityPattern jac_;
  int fail_after_;
  int calls_ = 0;
};

TEST(Slsqp, SolvesASmallNlpWithEqualityAndInequality) {
  TinyNlp nlp;
  NlpSolution sol;
  const NlpSummary s = nlopt::solve_with_slsqp(nlp, {}, sol);
  ASSERT_EQ(s.status.code, core::StatusCode::success) << s.status.message;
  EXPECT_NEAR(sol.z[0], 0.5, 1e-8);
  EXPECT_NEAR(sol.z[1], 1.5, 1e-8);
  EXPECT_NEAR(s.cost, 0.5, 1e-8);
  EXPECT_LT(s.c_max, 1e-8);
  EXPECT_GT(s.iterations, 0);
  EXPECT_EQ(static_cast<int>(s.iteration_log.size()), s.iterations);
  EXPECT_TRUE(std::isnan(s.kkt));  // SLSQP returns no multipliers
}

TEST(Slsqp, FailuresEndWithAStatus) {
  {  // A failed evaluation mid-solve.
    TinyNlp nlp(1);
    NlpSolution sol;
    const NlpSummary s = nlopt::solve_with_slsqp(nlp, {}, sol);
    EXPECT_EQ(s.status.code, core::StatusCode::nan_detected) << s.status.message;
  }
  {  // The iteration limit.
    TinyNlp nlp;
    NlpSolution sol;
    nlopt::SlsqpOptions o;
    o.max_iter = 1;
    const NlpSummary s = nlopt::solve_with_slsqp(nlp, o, sol);
    EXPECT_EQ(s.status.code, core::StatusCode::max_iterations) << s.status.message;
    EXPECT_EQ(sol.z.size(), 2U);
  }
  {  // Too many variables for a dense method.
    TinyNlp nlp;
    NlpSolution sol;
    nlopt::SlsqpOptions o;
    o.max_variables = 1;
    const NlpSummary s = nlopt::solve_with_slsqp(nlp, o, sol);
    EXPECT_EQ(s.status.code, core::StatusCode::invalid_input);
    EXPECT_NE(s.status.message.find("max_variables"), std::string::npos) << s.status.message;
  }
  {  // Bad options name the field.
    TinyNlp nlp;
    NlpSolution sol;
    nlopt::SlsqpOptions o;
    o.constraint_tol = 0.0;
    const NlpSummary s = nlopt::solve_with_slsqp(nlp, o, sol);
    EXPECT_EQ(s.status.code, core::StatusCode::invalid_input);
    EXPECT_NE(s.status.message.find("constraint_tol"), std::string::npos) << s.status.message;
  }
}

core::Ocp step_ocp(int horizon) {
  // 0.5 m along y in 4 s, inputs bounded by 4000 rpm, |v| <= 0.4, the tracking cost of Sec. 5.5.
  const auto assembly = problems::freeflyer::single_configuration();
  auto model = std::make_shared<problems::freeflyer::FreeFlyerModel>(
      problems::freeflyer::FreeFlyerModel::for_assembly(assembly));
  core::Ocp ocp(model, model->parameters(assembly), horizon, 4.0 / horizon);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(13);
  x0[6] = 1.0;
  Eigen::VectorXd goal = x0;
  goal[1] = 0.5;
  ocp.set_initial_state(x0);
  ocp.set_state_reference(goal);
  problems::freeflyer::add_nmpc_cost(ocp, 20.0, 20.0, 1.0, 20.0, 20.0);
  ocplab::testing::set_step_bounds(ocp, assembly);
  ocp.add_obstacle(core::SphereObstacle::fixed(Eigen::Vector3d(0.05, 0.25, 0.0), 0.02, 0.01, 0.02), "p");
  return ocp;
}

TEST(SlsqpOcp, ReachesIpoptsOptimumOnTheCondensedStep) {
  const core::Ocp ocp = step_ocp(20);
  const core::Trajectory guess{{}, ocp.initial_state().replicate(1, 21), Eigen::MatrixXd::Zero(6, 20)};
  auto ipopt = make_solver("ipopt");
  const OcpResult ri = ipopt->solve(ocp, guess);
  ASSERT_EQ(ri.summary.status.code, core::StatusCode::success) << ri.summary.status.message;
  for (const std::string transcription : {"", "multiple_shooting"}) {
    auto slsqp = make_solver("nlopt-slsqp", {.transcription = transcription});
    const OcpResult rs = slsqp->solve(ocp, guess);
    ASSERT_EQ(rs.summary.status.code, core::StatusCode::success) << transcription << ": " << rs.summary.status.message;
    EXPECT_EQ(rs.transcription, transcription.empty() ? "single_shooting" : transcription);
    EXPECT_NEAR(rs.summary.cost, ri.summary.cost, 1e-6 * ri.summary.cost) << transcription;
    EXPECT_LT(rs.summary.c_max, 1e-6);
    EXPECT_LT((rs.trajectory.u - ri.trajectory.u).cwiseAbs().maxCoeff(), 1e-3) << transcription;
    EXPECT_LT((rs.trajectory.x - ri.trajectory.x).cwiseAbs().maxCoeff(), 1e-4) << transcription;
    EXPECT_GE(ocp.min_obstacle_clearance(rs.trajectory.x), -1e-8);
    // A warm start from the solution ends in a few iterations (SLSQP's
    // quasi-Newton matrix restarts from the identity).
    const OcpResult again = slsqp->solve(ocp, guess, &rs);
    EXPECT_EQ(again.summary.status.code, core::StatusCode::success);
    EXPECT_LE(again.summary.iterations, 10) << transcription;
    EXPECT_LT(again.summary.iterations, rs.summary.iterations) << transcription;
    EXPECT_NEAR(again.summary.cost, rs.summary.cost, 1e-9 * rs.summary.cost);
  }
}

TEST(SlsqpOcp, OptionsAndSizeLimitsAreChecked) {
  try {
    (void)make_solver("nlopt-slsqp", {.options = {{"max_iter", "0"}}});
    ADD_FAILURE() << "max_iter 0 accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "planner.options.max_iter") << e.what();
  }
  try {
    (void)make_solver("nlopt-slsqp", {.options = {{"tol", "1e-6"}}});
    ADD_FAILURE() << "an unknown option accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "planner.options.tol") << e.what();
  }
  EXPECT_THROW((void)make_solver("nlopt-slsqp", {.transcription = "pseudospectral"}), core::ValidationError);
  // A 1000-interval plan is far beyond a dense method: refused before solving, with the reason.
  const core::Ocp big = step_ocp(1000);
  auto slsqp = make_solver("nlopt-slsqp");
  const OcpResult r = slsqp->solve(big, {{}, big.initial_state().replicate(1, 1001), Eigen::MatrixXd::Zero(6, 1000)});
  EXPECT_EQ(r.summary.status.code, core::StatusCode::invalid_input);
  EXPECT_NE(r.summary.status.message.find("6000 variables"), std::string::npos) << r.summary.status.message;
  EXPECT_LT(r.summary.solve_time_s, 0.5);
}

}  // namespace
}  // namespace ocplab::backends
