// The commands model, verify-plant and plan, called in process (run_<command>), and
// the ocplab binary itself (path injected by CMake as OCPLAB_CLI) for what only it
// does: the help, CLI11's parse errors and the exit code of the command that ran.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"
#include "version_info.hpp"  // OCPLAB_GIT_COMMIT of this build

namespace {

using ocplab::apps::ModelArgs;
using ocplab::apps::PlanArgs;
using ocplab::apps::VerifyPlantArgs;
using ocplab::testing::call;
using ocplab::testing::CliRun;
using ocplab::testing::CommandCall;
using ocplab::testing::IsBadInput;

CliRun run(const std::string& args) { return ocplab::testing::run_cli(args); }

CommandCall model(const std::string& configuration, bool json) {
  ModelArgs a;
  a.configuration = configuration;
  a.json = json;
  return call(ocplab::apps::run_model, a);
}

TEST(Cli, ModelJsonHasTheDocumentedKeys) {
  for (const char* config : {"single", "payload", "formation"}) {
    const CommandCall r = model(config, true);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    for (const char* key : {"mass", "com", "inertia", "lambda_rpm", "vehicles"}) EXPECT_TRUE(j.contains(key)) << key;
    for (const auto& v : j["vehicles"]) {
      for (const char* key : {"name", "offset", "actuation"}) EXPECT_TRUE(v.contains(key)) << key;
    }
  }
}

TEST(Cli, UnknownConfigurationIsABadInputError) {
  const CommandCall r = model("triple", false);
  EXPECT_TRUE(IsBadInput(r, "configuration"));
  EXPECT_NE(r.err.find("configuration: unknown configuration 'triple'"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST(Cli, HelpListsSubcommands) {
  const CliRun r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("model"), std::string::npos);
  EXPECT_NE(r.output.find("verify-plant"), std::string::npos);
}

TEST(Cli, TheBinaryExitsWithTheCodeAndOutputOfTheCommand) {
  // 0 and 2 through the binary, the same as in process (1: CliQp.SolverFailureExitsOne...).
  for (const auto& [configuration, code] : {std::pair<std::string, int>{"payload", 0}, {"triple", 2}}) {
    SCOPED_TRACE(configuration);
    const CliRun bin = ocplab::testing::run_cli("model " + configuration + " --json", "", false);
    const CommandCall in = model(configuration, true);
    EXPECT_EQ(bin.exit_code, code) << bin.output;
    EXPECT_EQ(in.exit_code, code) << in.err;
    EXPECT_EQ(bin.output, in.out);
  }
  const CliRun err = run("verify-plant --config triple");
  EXPECT_EQ(err.exit_code, 2);
  EXPECT_EQ(err.output.rfind("ocplab: error: configuration: unknown configuration 'triple'", 0), 0u) << err.output;
}

TEST(Cli, VersionPrintsTheProjectVersionAndCommit) {
  const CliRun r = run("--version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  // The commit the build saw (the same generated header the binary was compiled with).
  const std::string commit = OCPLAB_GIT_COMMIT;
  if (commit.empty()) {
    EXPECT_EQ(r.output, "ocplab " OCPLAB_TEST_VERSION "\n");
    return;
  }
  EXPECT_EQ(r.output, "ocplab " OCPLAB_TEST_VERSION " (commit " + commit + ")\n");
  // 12 hex digits of a commit the repository has, "-dirty" when the tree differed from it.
  const std::string hash = commit.substr(0, 12);
  EXPECT_EQ(hash.find_first_not_of("0123456789abcdef"), std::string::npos) << commit;
  EXPECT_TRUE(commit.size() == 12 || commit.substr(12) == "-dirty") << commit;
  const CliRun known = ocplab::testing::run_command("git -C '" OCPLAB_TEST_SOURCE_DIR "' cat-file -e " + hash +
                                                    "^{commit} 2>&1");
  EXPECT_EQ(known.exit_code, 0) << hash << ": " << known.output;
}

TEST(Cli, ParseErrorsAreCli11s) {
  // Before any command runs: CLI11's message and exit code (not the commands' 0/1/2).
  const CliRun extra = run("run --nosuch");
  EXPECT_EQ(extra.exit_code, 109) << extra.output;
  EXPECT_NE(extra.output.find("The following argument was not expected: --nosuch"), std::string::npos)
      << extra.output;
  const CliRun missing = run("sweep step");
  EXPECT_EQ(missing.exit_code, 106) << missing.output;
  EXPECT_NE(missing.output.find("--set is required"), std::string::npos) << missing.output;
  const CliRun none = run("");
  EXPECT_EQ(none.exit_code, 106) << none.output;
  EXPECT_NE(none.output.find("A subcommand is required"), std::string::npos) << none.output;
  const CliRun type = run("montecarlo step --runs many");
  EXPECT_EQ(type.exit_code, 104) << type.output;
  EXPECT_NE(type.output.find("Could not convert: --runs = many"), std::string::npos) << type.output;
  EXPECT_EQ(type.output.find("montecarlo step:"), std::string::npos) << type.output;  // nothing ran
}

TEST(Cli, OptionsReachTheCommand) {
  // Every option of verify-plant changes what it prints or writes.
  const std::string csv = ::testing::TempDir() + "/verify_plant_cli.csv";
  std::filesystem::remove(csv);
  const CliRun r = run("verify-plant --config payload --drag --csv " + csv);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("configuration payload, drag on"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("wrote " + csv), std::string::npos) << r.output;
  EXPECT_TRUE(std::filesystem::exists(csv));
}

TEST(Cli, BadInputThroughTheBinaryExitsTwoWithTheFieldNamed) {
  // One bad option per command, each rejected before anything runs: the option reached
  // the command's Args, and its ValidationError became exit code 2 and one line.
  const std::string tmp = ::testing::TempDir() + "/cli_bad";
  std::filesystem::remove_all(tmp);
  const struct {
    std::string args, line;
  } cases[] = {
      {"plan step --backend nosuch --out " + tmp, "backend: unknown backend 'nosuch'"},
      {"run step --plan " + tmp + "/none.csv --out " + tmp, tmp + "/none.csv: cannot read the plan"},
      {"sweep step --set controller.NN=1 --out " + tmp, "--set controller.NN: "},
      {"sweep step --set controller.N=5 --shard 3/2 --out " + tmp, "--shard: "},
      {"sweep step --set controller.N=5 --jobs 0 --out " + tmp, "--jobs: must be >= 1"},
      {"sweep-merge " + tmp + "/none --out " + tmp, tmp + "/none: no sweep.json"},
      {"montecarlo step --seed 3 --replay -1 --out " + tmp, "replay: must be a run index >= 0, got -1"},
      {"tune step --param controller.W_p --metric speed --out " + tmp, "--metric: "},
      {"tune step --param controller.nosuch --out " + tmp, "--param controller.nosuch: not a key of the scenario"},
      {"qp " + tmp + "/none.json", tmp + "/none.json: cannot open the file"},
  };
  for (const auto& c : cases) {
    const CliRun r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.output;
    EXPECT_EQ(r.output.rfind("ocplab: error: " + c.line, 0), 0u) << c.args << "\n" << r.output;
    EXPECT_EQ(r.output.find('\n'), r.output.size() - 1) << c.args << "\n" << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(tmp));
}

}  // namespace

namespace {

double max_linear_difference(const std::string& output) {
  const auto pos = output.find("max |plant - model|: linear ");
  EXPECT_NE(pos, std::string::npos) << output;
  if (pos == std::string::npos) return -1.0;
  double lin = -1.0, ang = -1.0;
  EXPECT_EQ(std::sscanf(output.c_str() + pos, "max |plant - model|: linear %lf m/s^2, angular %lf", &lin, &ang), 2);
  return std::max(lin, ang);
}

TEST(Cli, VerifyPlantAgreesWithoutDragAndWritesCsv) {
  const std::string csv = ::testing::TempDir() + "/verify_plant.csv";
  std::filesystem::remove(csv);
  VerifyPlantArgs a;
  a.configuration = "formation";
  a.csv = csv;
  const CommandCall r = call(ocplab::apps::run_verify_plant, a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double diff = max_linear_difference(r.out);
  EXPECT_GE(diff, 0.0);
  EXPECT_LT(diff, 1e-12);
  EXPECT_TRUE(std::filesystem::exists(csv));
}

TEST(Cli, VerifyPlantWithDragShowsADifference) {
  VerifyPlantArgs a;
  a.drag = true;
  const CommandCall r = call(ocplab::apps::run_verify_plant, a);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("configuration single, drag on"), std::string::npos) << r.out;
  EXPECT_GT(max_linear_difference(r.out), 1e-6);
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

bool exists(const std::string& path) { return std::filesystem::exists(path); }

CommandCall plan(const std::string& scenario, const std::string& out, const std::string& backend = "") {
  PlanArgs a;
  a.scenario = scenario;
  a.out = out;
  a.backend = backend;
  return call(ocplab::apps::run_plan, a);
}

nlohmann::json plan_json(const std::string& out) {
  FILE* f = std::fopen((out + "/plan.json").c_str(), "r");
  EXPECT_NE(f, nullptr) << out;
  if (f == nullptr) return nullptr;
  const auto j = nlohmann::json::parse(f);
  std::fclose(f);
  return j;
}

TEST(Cli, PlanWritesCsvAndJsonWithTheDocumentedKeys) {
  const std::string out = ::testing::TempDir() + "/plan_ok";
  const CommandCall r = plan(write_planar_scenario("tiny", ""), out);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("planning tiny (41 knots, nx 6, nu "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("wrote " + out + "/plan.json and plan.csv"), std::string::npos) << r.out;
  const auto j = plan_json(out);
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
  const std::string path = write_planar_scenario("tiny_slsqp", "");
  const std::string ipopt = ::testing::TempDir() + "/plan_ipopt", slsqp = ::testing::TempDir() + "/plan_slsqp";
  ASSERT_EQ(plan(path, ipopt).exit_code, 0);
  const CommandCall r = plan(path, slsqp, "nlopt-slsqp");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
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
  ASSERT_EQ(plan(write_planar_scenario("tiny_ok", ""), out).exit_code, 0);
  ASSERT_TRUE(exists(out + "/plan.csv"));
  // Two iterations cannot solve it: exit 1, plan.json says why, the old plan.csv is gone.
  const CommandCall r = plan(write_planar_scenario("tiny_fail", "max_iter: 2, hessian_approximation: exact"), out);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("(no plan.csv: the solve did not succeed)"), std::string::npos) << r.out;
  const auto j = plan_json(out);
  EXPECT_EQ(j["status"], "max_iterations");
  EXPECT_FALSE(exists(out + "/plan.csv"));
}

CommandCall plan_warm(const std::string& scenario, const std::string& out, const std::string& backend,
                      const std::string& warm, const std::string& guess = "") {
  PlanArgs a;
  a.scenario = scenario;
  a.out = out;
  a.backend = backend;
  a.warm_start = warm;
  a.guess = guess;
  return call(ocplab::apps::run_plan, a);
}

TEST(Cli, AWarmStartFromTheSameProblemsPlanConvergesAtOnceWithItsCost) {
  // The bounded inputs are active, so a cold AL start needs several multiplier updates; the
  // plan's own multipliers and penalty (warm_start.json) need none.  Ipopt: its primal-dual point.
  const std::string path = write_planar_scenario("tiny_warm", "");
  for (const std::string backend : {"altro", "ipopt"}) {
    const std::string cold = ::testing::TempDir() + "/warm_cold_" + backend, warm = ::testing::TempDir() + "/warm_" + backend;
    ASSERT_EQ(plan_warm(path, cold, backend, "").exit_code, 0);
    ASSERT_TRUE(exists(cold + "/warm_start.json")) << backend;
    const CommandCall r = plan_warm(path, warm, backend, cold);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    const auto jc = plan_json(cold), jw = plan_json(warm);
    EXPECT_EQ(jw["status"], "success") << backend;
    EXPECT_GT(jc["iterations"].get<int>(), 3) << backend;  // the cold start is not already one step
    EXPECT_LE(jw["iterations"].get<int>(), 3) << backend << ": cold " << jc["iterations"];
    EXPECT_NEAR(jw["cost"].get<double>(), jc["cost"].get<double>(), 1e-6 * jc["cost"].get<double>()) << backend;
    EXPECT_LE(jw["c_max"].get<double>(), 1e-5) << backend;
  }
  // --guess with the same plan.csv alone starts ALTRO's AL from zero multipliers: no faster than cold.
  const std::string guessed = ::testing::TempDir() + "/warm_guess";
  ASSERT_EQ(plan_warm(path, guessed, "altro", "", ::testing::TempDir() + "/warm_cold_altro/plan.csv").exit_code, 0);
  EXPECT_GT(plan_json(guessed)["iterations"].get<int>(), 3);
}

TEST(Cli, AWarmStartThatDoesNotFitIsRejectedWithTheFieldNamed) {
  const std::string path = write_planar_scenario("tiny_warm_bad", "");
  const std::string dir = ::testing::TempDir() + "/warm_bad_src", out = ::testing::TempDir() + "/warm_bad_out";
  ASSERT_EQ(plan_warm(path, dir, "altro", "").exit_code, 0);
  std::filesystem::remove_all(out);
  // Another backend, another grid, no such directory, --guess beside it, a damaged file.
  EXPECT_TRUE(IsBadInput(plan_warm(path, out, "ipopt", dir), "--warm-start"));
  const std::string longer = ::testing::TempDir() + "/tiny_warm_long.yaml";
  {
    std::string text;
    FILE* f = std::fopen(path.c_str(), "r");
    for (int ch = std::fgetc(f); ch != EOF; ch = std::fgetc(f)) text += static_cast<char>(ch);
    std::fclose(f);
    text.replace(text.find("knots: 41"), 9, "knots: 51");
    f = std::fopen(longer.c_str(), "w");
    std::fputs(text.c_str(), f);
    std::fclose(f);
  }
  const CommandCall knots = plan_warm(longer, out, "altro", dir);
  EXPECT_TRUE(IsBadInput(knots, "--warm-start"));
  EXPECT_NE(knots.err.find("knots 41, the problem has 51"), std::string::npos) << knots.err;
  EXPECT_TRUE(IsBadInput(plan_warm(path, out, "altro", dir + "_none"), "--warm-start"));
  EXPECT_TRUE(IsBadInput(plan_warm(path, out, "altro", dir, dir + "/plan.csv"), "--warm-start"));
  {
    FILE* f = std::fopen((dir + "/warm_start.json").c_str(), "w");
    std::fputs("{\"backend\": \"altro\", \"knots\": 41", f);
    std::fclose(f);
  }
  EXPECT_TRUE(IsBadInput(plan_warm(path, out, "altro", dir), "--warm-start"));
  EXPECT_FALSE(exists(out));  // nothing written
  // A failed solve leaves no warm start behind, as no plan.csv.
  ASSERT_EQ(plan_warm(path, dir, "ipopt", "").exit_code, 0);
  ASSERT_TRUE(exists(dir + "/warm_start.json"));
  ASSERT_EQ(plan(write_planar_scenario("tiny_warm_fail", "max_iter: 2, hessian_approximation: exact"), dir).exit_code, 1);
  EXPECT_FALSE(exists(dir + "/warm_start.json"));
}

TEST(Cli, PlanRejectsABadScenarioWithTheFieldNamed) {
  const std::string out = ::testing::TempDir() + "/plan_bad";
  std::filesystem::remove_all(out);
  EXPECT_TRUE(IsBadInput(plan(write_planar_scenario("bad_opt", "tol: -1"), out), "planner.options.tol"));
  EXPECT_TRUE(IsBadInput(plan("no_such_scenario", out), "scenario"));
  const CommandCall backend = plan(write_planar_scenario("bad_backend", ""), out, "nosuch");
  EXPECT_TRUE(IsBadInput(backend, "backend"));
  EXPECT_NE(backend.err.find("unknown backend 'nosuch'"), std::string::npos) << backend.err;
  EXPECT_FALSE(exists(out));  // nothing written
}

}  // namespace

namespace {

TEST(Cli, ModelOfAScenarioDescribesItsFamilyAndProperties) {
  const CommandCall r = model("step_payload", true);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["family"], "freeflyer");
  EXPECT_EQ(j["nx"], 13);
  EXPECT_EQ(j["nu"], 6);
  EXPECT_EQ(j["properties"]["configuration"], "payload");
  EXPECT_NEAR(j["properties"]["mass"].get<double>(), 12.047, 1e-12);
  EXPECT_EQ(j["state_groups"][2]["kind"], "quaternion");
  EXPECT_TRUE(IsBadInput(model("nowhere.yaml", false), "configuration"));
}

}  // namespace
