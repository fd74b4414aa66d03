// `ocplab tune`: the metric and the checks of control/tune.hpp, and the command's bad
// input (called in process, run_tune).  The search itself flies in test_planar_cli.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <string>

#include "control/tune.hpp"
#include "core/validation.hpp"
#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"

namespace ocplab::control {
namespace {

namespace fs = std::filesystem;

ExperimentResult run_with(double p_rms, double att_rms, double energy, bool ok = true) {
  ExperimentResult r;
  r.status = core::Status::Success();
  if (!ok) r.status.code = core::StatusCode::diverged;
  r.summary.error_labels = {"p", "v", kAttitudeLabel};
  r.summary.errors = {Stats{}, Stats{}, Stats{}};
  r.summary.errors[0].rms = p_rms;
  r.summary.errors[1].rms = 1.0;  // not in the metric
  r.summary.errors[2].rms = att_rms;
  r.summary.energy = energy;
  return r;
}

TEST(Tune, MetricIsTrackingInMillimetresAndMilliradiansPlusEnergy) {
  EXPECT_NEAR(tune_metric("tracking", run_with(2e-3, 1e-3, 0.5)), 5.0, 1e-12);
  EXPECT_NEAR(tune_metric("tracking_effort", run_with(2e-3, 1e-3, 0.5)), 5.5, 1e-12);
  // A run that did not succeed, or a non-finite figure, scores 1e6.
  EXPECT_EQ(tune_metric("tracking", run_with(2e-3, 1e-3, 0.5, false)), 1e6);
  EXPECT_EQ(tune_metric("tracking", run_with(std::numeric_limits<double>::quiet_NaN(), 1e-3, 0.5)), 1e6);
}

std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::ValidationError& e) {
    return e.field();
  }
  return "(no error)";
}

TEST(Tune, ProblemIsInLog10OfTheScenariosWeightsAndBadOptionsNameTheField) {
  const problems::Scenario step = problems::load_scenario(problems::resolve_scenario("step"));
  TuneOptions o;
  o.params = {"controller.W_p", "controller.W_u"};  // 20 and 1 in step.yaml
  o.lower = 2.0;
  const TuneProblem p = make_tune_problem(step, o);
  ASSERT_EQ(p.x0.size(), 2u);
  EXPECT_NEAR(p.x0[0], std::log10(20.0), 1e-12);
  EXPECT_NEAR(p.x0[1], std::log10(2.0), 1e-12);  // clamped into [lower, upper]
  EXPECT_NEAR(p.lower[1], std::log10(2.0), 1e-12);
  EXPECT_NEAR(p.upper[0], 4.0, 1e-12);
  EXPECT_EQ(p.search.algorithm, "bobyqa");
  EXPECT_EQ(p.search.max_evaluations, 40);
  const auto with = [&](const std::function<void(TuneOptions&)>& change) {
    TuneOptions bad;
    bad.params = {"controller.W_p"};
    change(bad);
    return field_of([&] { (void)make_tune_problem(step, bad); });
  };
  EXPECT_EQ(with([](TuneOptions&) {}), "(no error)");
  EXPECT_EQ(with([](TuneOptions& b) { b.metric = "speed"; }), "--metric");
  EXPECT_EQ(with([](TuneOptions& b) { b.lower = 0.0; }), "--lower");
  EXPECT_EQ(with([](TuneOptions& b) { b.upper = 1e-3; }), "--lower");
  EXPECT_EQ(with([](TuneOptions& b) { b.params = {"controller.nosuch"}; }), "--param controller.nosuch");
  EXPECT_EQ(with([](TuneOptions& b) { b.params = {"planner.backend"}; }), "--param planner.backend");
  EXPECT_EQ(with([](TuneOptions& b) { b.algorithm = "nelder"; }), "algorithm");
  EXPECT_EQ(with([](TuneOptions& b) { b.max_evaluations = 1; }), "max_evaluations");
}

TEST(TuneCommand, BadInputIsRejectedWithTheFieldNamedBeforeAnythingIsWritten) {
  const std::string root = testing::fresh_directory("tune_bad");
  const std::string scenario = root + "/zero.yaml";
  std::ofstream(scenario) << "name: zero\nmodel: {family: freeflyer, configuration: single}\n"
                             "horizon: {knots: 21, dt: 0.1}\ninitial: {p: [0, 0, 5]}\ngoal: {p: [0, 0.2, 5]}\n"
                             "cost: {weights: {p: 1, u: 1}}\ncontroller: {N: 10, W_u: 0}\n"
                             "simulation: {reference: setpoint, duration: 1}\n";
  const auto tune = [&](const std::string& scenario_arg, const std::string& param,
                        const std::function<void(apps::TuneArgs&)>& change = {}) {
    apps::TuneArgs a;
    a.scenario = scenario_arg;
    a.params = {param};
    a.out = root + "/out";
    if (change) change(a);
    return testing::call(apps::run_tune, a);
  };
  EXPECT_TRUE(testing::IsBadInput(tune("no_such_scenario", "controller.W_p"), "scenario"));
  EXPECT_TRUE(testing::IsBadInput(tune(scenario, "controller.W_u"), "--param controller.W_u"));
  EXPECT_TRUE(testing::IsBadInput(tune(scenario, "controller.scheme"), "--param controller.scheme"));
  EXPECT_TRUE(testing::IsBadInput(tune(scenario, "controller.W_p", [](apps::TuneArgs& a) { a.metric = "speed"; }),
                                  "--metric"));
  EXPECT_TRUE(testing::IsBadInput(tune(scenario, "controller.W_p", [](apps::TuneArgs& a) { a.max_evals = 0; }),
                                  "max_evaluations"));
  EXPECT_FALSE(fs::exists(root + "/out"));
}

}  // namespace
}  // namespace ocplab::control
