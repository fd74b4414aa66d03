// End-to-end checks of the ocplab binary (path injected by CMake as OCPLAB_CLI).
#include <gtest/gtest.h>

#include "tests/support/cli_run.hpp"

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

namespace {

using ocplab::testing::CliRun;

CliRun run(const std::string& args) { return ocplab::testing::run_cli(args); }

TEST(Cli, ModelJsonHasTheDocumentedKeys) {
  for (const char* config : {"single", "payload", "formation"}) {
    const CliRun r = run(std::string("model ") + config + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto j = nlohmann::json::parse(r.output);
    for (const char* key : {"mass", "com", "inertia", "lambda_rpm", "vehicles"}) EXPECT_TRUE(j.contains(key)) << key;
    for (const auto& v : j["vehicles"]) {
      for (const char* key : {"name", "offset", "actuation"}) EXPECT_TRUE(v.contains(key)) << key;
    }
  }
}

TEST(Cli, UnknownConfigurationIsABadInputError) {
  const CliRun r = run("model triple");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("configuration: unknown configuration 'triple'"), std::string::npos) << r.output;
}

TEST(Cli, HelpListsSubcommands) {
  const CliRun r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("model"), std::string::npos);
  EXPECT_NE(r.output.find("verify-plant"), std::string::npos);
}

}  // namespace

namespace {

TEST(Cli, VerifyPlantAgreesWithoutDragAndWritesCsv) {
  const std::string csv = ::testing::TempDir() + "/verify_plant.csv";
  const CliRun r = run("verify-plant --config formation --csv " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto pos = r.output.find("max |plant - model|: linear ");
  ASSERT_NE(pos, std::string::npos) << r.output;
  double lin = 1.0, ang = 1.0;
  ASSERT_EQ(std::sscanf(r.output.c_str() + pos, "max |plant - model|: linear %lf m/s^2, angular %lf", &lin, &ang), 2);
  EXPECT_LT(lin, 1e-12);
  EXPECT_LT(ang, 1e-12);
  FILE* f = std::fopen(csv.c_str(), "r");
  ASSERT_NE(f, nullptr);
  std::fclose(f);
}

TEST(Cli, VerifyPlantWithDragShowsADifference) {
  const CliRun r = run("verify-plant --drag");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto pos = r.output.find("max |plant - model|: linear ");
  double lin = 0.0, ang = 0.0;
  ASSERT_EQ(std::sscanf(r.output.c_str() + pos, "max |plant - model|: linear %lf m/s^2, angular %lf", &lin, &ang), 2);
  EXPECT_GT(lin, 1e-6);
}

}  // namespace

namespace {

/// A small planar scenario written to a temporary file (fast to plan).
std::string write_planar_scenario(const std::string& name, const std::string& planner_options) {
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f,
               "name: %s\nmodel: {family: planar}\nhorizon: {knots: 41, dt: 0.2}\n"
               "initial: {p: [0, 0]}\ngoal: {p: [0.5, 0.2], v: [0, 0], yaw: 0, yaw_rate: 0}\n"
               "cost: {type: lqr_tracking, weights: {p: 1, v: 1, yaw: 1, yaw_rate: 1, u: 1}}\n"
               "bounds: {u: [0, 0.5]}\nplanner: {backend: ipopt, options: {%s}}\n",
               name.c_str(), planner_options.c_str());
  std::fclose(f);
  return path;
}

bool exists(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (f) std::fclose(f);
  return f != nullptr;
}

TEST(Cli, PlanWritesCsvAndJsonWithTheDocumentedKeys) {
  const std::string out = ::testing::TempDir() + "/plan_ok";
  const CliRun r = run("plan " + write_planar_scenario("tiny", "") + " --out " + out);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  FILE* f = std::fopen((out + "/plan.json").c_str(), "r");
  ASSERT_NE(f, nullptr);
  const auto j = nlohmann::json::parse(f);
  std::fclose(f);
  for (const char* key : {"status", "backend", "transcription", "iterations", "cost", "c_max", "solve_time_s", "knots"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["knots"], 41);
  EXPECT_LE(j["c_max"].get<double>(), 1e-6);
  // plan.csv: a header and one row per knot.
  FILE* c = std::fopen((out + "/plan.csv").c_str(), "r");
  ASSERT_NE(c, nullptr);
  int lines = 0;
  for (int ch = std::fgetc(c); ch != EOF; ch = std::fgetc(c)) lines += ch == '\n';
  std::fclose(c);
  EXPECT_EQ(lines, 42);
}

TEST(Cli, PlanWithSlsqpOnTheCondensedNlpMatchesIpopt) {
  // nlopt-slsqp defaults to single shooting: the goal's equalities are constraint rows of the
  // rollout; the same optimum as Ipopt's multiple shooting.
  auto plan_json = [](const std::string& out) {
    FILE* f = std::fopen((out + "/plan.json").c_str(), "r");
    EXPECT_NE(f, nullptr);
    const auto j = nlohmann::json::parse(f);
    std::fclose(f);
    return j;
  };
  const std::string path = write_planar_scenario("tiny_slsqp", "");
  const std::string ipopt = ::testing::TempDir() + "/plan_ipopt", slsqp = ::testing::TempDir() + "/plan_slsqp";
  ASSERT_EQ(run("plan " + path + " --out " + ipopt).exit_code, 0);
  const CliRun r = run("plan " + path + " --backend nlopt-slsqp --out " + slsqp);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto ji = plan_json(ipopt), js = plan_json(slsqp);
  EXPECT_EQ(js["backend"], "nlopt-slsqp");
  EXPECT_EQ(js["transcription"], "single_shooting");
  EXPECT_EQ(js["status"], "success");
  EXPECT_LE(js["c_max"].get<double>(), 1e-6);
  EXPECT_TRUE(js["kkt"].is_null());  // SLSQP returns no multipliers
  EXPECT_NEAR(js["cost"].get<double>(), ji["cost"].get<double>(), 1e-5 * ji["cost"].get<double>());
  EXPECT_TRUE(exists(slsqp + "/plan.csv"));
}

TEST(Cli, FailedPlanWritesItsStatusAndNoTrajectoryFile) {
  const std::string out = ::testing::TempDir() + "/plan_fail";
  ASSERT_EQ(run("plan " + write_planar_scenario("tiny_ok", "") + " --out " + out).exit_code, 0);
  ASSERT_TRUE(exists(out + "/plan.csv"));
  // Two iterations cannot solve it: exit 1, plan.json says why, the old plan.csv is gone.
  const CliRun r = run("plan " + write_planar_scenario("tiny_fail", "max_iter: 2, hessian_approximation: exact") +
                       " --out " + out);
  EXPECT_EQ(r.exit_code, 1) << r.output;
  FILE* f = std::fopen((out + "/plan.json").c_str(), "r");
  ASSERT_NE(f, nullptr);
  const auto j = nlohmann::json::parse(f);
  std::fclose(f);
  EXPECT_EQ(j["status"], "max_iterations");
  EXPECT_FALSE(exists(out + "/plan.csv"));
}

TEST(Cli, PlanRejectsABadScenarioWithTheFieldNamed) {
  const std::string path = write_planar_scenario("bad_opt", "tol: -1");
  const CliRun r = run("plan " + path + " --out " + ::testing::TempDir() + "/plan_bad");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("planner.options.tol"), std::string::npos) << r.output;
}

}  // namespace

namespace {

TEST(Cli, ModelOfAScenarioDescribesItsFamilyAndProperties) {
  const CliRun r = run("model step_payload --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j["family"], "freeflyer");
  EXPECT_EQ(j["nx"], 13);
  EXPECT_EQ(j["nu"], 6);
  EXPECT_EQ(j["properties"]["configuration"], "payload");
  EXPECT_NEAR(j["properties"]["mass"].get<double>(), 12.047, 1e-12);
  EXPECT_EQ(j["state_groups"][2]["kind"], "quaternion");
  const CliRun bad = run("model nowhere.yaml");
  EXPECT_EQ(bad.exit_code, 2);
}

}  // namespace
