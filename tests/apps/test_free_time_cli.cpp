// A free-time plan (horizon.free_time) through the CLI: plan.json's final time and
// plan.csv's times, `ocplab run --plan` tracking it (Ipopt's and ALTRO's), `ocplab plan
// --guess` taking it, bad limits rejected with the field named.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <nlohmann/json.hpp>

#include "tests/apps/command_call.hpp"

namespace ocplab::apps {
namespace {

using testing::call;

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

/// `ocplab plan` of a shipped scenario into dir/plan, then (when it succeeded) `ocplab run
/// --plan` of that plan.csv into dir/run; the callers assert both exit codes.
struct PlannedAndFlown {
  testing::CommandCall plan, run;
  nlohmann::json plan_json, summary;
};
PlannedAndFlown plan_and_fly(const std::string& scenario, const std::string& backend, const std::string& dir) {
  PlannedAndFlown out;
  PlanArgs plan;
  plan.scenario = scenario;
  plan.backend = backend;
  plan.out = dir + "/plan";
  out.plan = call(run_plan, plan);
  if (out.plan.exit_code != 0) return out;
  out.plan_json = read_json(plan.out + "/plan.json");
  RunArgs run;
  run.scenario = scenario;
  run.plan = plan.out + "/plan.csv";
  run.out = dir + "/run";
  out.run = call(run_run, run);
  if (out.run.exit_code == 0) out.summary = read_json(run.out + "/summary.json");
  return out;
}

TEST(FreeTimeCli, PlanReportsItsFinalTimeAndRunAndGuessTakeThePlan) {
#ifndef NDEBUG
  GTEST_SKIP() << "slow without optimization (run it in Release)";
#endif
  const std::string dir = (std::filesystem::path(::testing::TempDir()) / "free_time_cli").string();
  const PlannedAndFlown f = plan_and_fly("step_min_time", "", dir);
  ASSERT_EQ(f.plan.exit_code, 0) << f.plan.out << f.plan.err;
  const nlohmann::json& j = f.plan_json;
  const double final_time = j.at("final_time_s").get<double>();
  EXPECT_TRUE(j.at("free_time").get<bool>());
  EXPECT_GT(final_time, 12.5);   // 5 m at the speed bound 0.4 m/s
  EXPECT_LT(final_time, 100.0);  // the thesis's fixed duration
  EXPECT_NEAR(j.at("dt").get<double>(), final_time / 100.0, 1e-12);
  // plan.csv's last row is at the final time (6 decimals).
  std::ifstream csv(dir + "/plan/plan.csv");
  std::string line, last;
  while (std::getline(csv, line))
    if (!line.empty()) last = line;
  EXPECT_NEAR(std::stod(last.substr(0, last.find(','))), final_time, 1e-6);

  ASSERT_EQ(f.run.exit_code, 0) << f.run.out << f.run.err;
  const nlohmann::json& summary = f.summary;
  EXPECT_EQ(summary.at("status").get<std::string>(), "success");
  EXPECT_NEAR(summary.at("simulated_s").get<double>(), final_time, 0.1);  // the plan's duration, on ts = 0.1 s
  EXPECT_LT(summary.at("tracking").at("p_max").get<double>(), 0.02);

  PlanArgs again;
  again.scenario = "step_min_time";
  again.guess = dir + "/plan/plan.csv";
  again.out = dir + "/again";
  const testing::CommandCall g = call(run_plan, again);
  ASSERT_EQ(g.exit_code, 0) << g.out << g.err;
  EXPECT_NEAR(read_json(again.out + "/plan.json").at("final_time_s").get<double>(), final_time, 1e-4 * final_time);
}

/// ALTRO's minimum-time plan of obstacle_min_time through the CLI (`ocplab plan --backend
/// altro`), flown in closed loop by `ocplab run --plan`: success, on the plan's duration,
/// clear of the obstacle.
TEST(FreeTimeCli, AltroPlansObstacleMinTimeAndTheClosedLoopFliesIt) {
#ifndef NDEBUG
  GTEST_SKIP() << "slow without optimization (run it in Release)";
#endif
  const std::string dir = (std::filesystem::path(::testing::TempDir()) / "free_time_cli_altro").string();
  const PlannedAndFlown f = plan_and_fly("obstacle_min_time", "altro", dir);
  ASSERT_EQ(f.plan.exit_code, 0) << f.plan.out << f.plan.err;
  const nlohmann::json& j = f.plan_json;
  EXPECT_EQ(j.at("backend").get<std::string>(), "altro");
  EXPECT_EQ(j.at("status").get<std::string>(), "success");
  const double final_time = j.at("final_time_s").get<double>();
  EXPECT_GT(final_time, 10.0 / 0.4);  // 10 m at the speed bound 0.4 m/s
  EXPECT_LT(final_time, 100.0);       // the thesis's fixed duration
  EXPECT_NEAR(j.at("dt").get<double>(), final_time / 100.0, 1e-12);
  EXPECT_LE(j.at("c_max").get<double>(), 1e-5);
  EXPECT_GE(j.at("min_obstacle_clearance_m").get<double>(), -1e-5);

  ASSERT_EQ(f.run.exit_code, 0) << f.run.out << f.run.err;
  const nlohmann::json& summary = f.summary;
  EXPECT_EQ(summary.at("status").get<std::string>(), "success");
  EXPECT_NEAR(summary.at("simulated_s").get<double>(), final_time, 0.1);
  EXPECT_LT(summary.at("tracking").at("p_max").get<double>(), 0.02);
  EXPECT_GE(summary.at("min_obstacle_clearance_m").get<double>(), 0.0);
}

TEST(FreeTimeCli, AltroRejectsBadTimeLimitsWithTheFieldNamed) {
  std::ifstream in(std::string(OCPLAB_TEST_SOURCE_DIR) + "/problems/freeflyer/scenarios/step_min_time.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string shipped = "free_time: {min: 1, max: 100, weight: 1}";
  ASSERT_NE(text.find(shipped), std::string::npos);
  const std::string dir = (std::filesystem::path(::testing::TempDir()) / "free_time_cli_bad").string();
  std::filesystem::create_directories(dir);
  for (const auto& [limits, field] : {std::pair{"free_time: {min: 5, max: 2}", "horizon.free_time.max"},
                                      std::pair{"free_time: {min: 0, max: 2}", "horizon.free_time.min"},
                                      std::pair{"free_time: {min: 1, max: 2, weight: -1}", "horizon.free_time.weight"}}) {
    SCOPED_TRACE(limits);
    std::string bad = text;
    bad.replace(bad.find(shipped), shipped.size(), limits);
    const std::string file = dir + "/bad.yaml";
    std::ofstream(file) << bad;
    PlanArgs plan;
    plan.scenario = file;
    plan.backend = "altro";
    plan.out = dir + "/plan";
    const testing::CommandCall p = call(run_plan, plan);
    EXPECT_EQ(p.exit_code, 2) << p.out << p.err;
    EXPECT_NE(p.err.find(std::string(field) + ": "), std::string::npos) << p.err;
    EXPECT_FALSE(std::filesystem::exists(plan.out + "/plan.json"));
  }
}

}  // namespace
}  // namespace ocplab::apps
