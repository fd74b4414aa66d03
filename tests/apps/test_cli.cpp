// End-to-end checks of the ocplab binary (path injected by CMake as OCPLAB_CLI).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

namespace {

struct CliRun {
  int exit_code;
  std::string output;  // stdout and stderr
};

CliRun run(const std::string& args) {
  const std::string cmd = std::string(OCPLAB_CLI) + " " + args + " 2>&1";
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (pipe && fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = pipe ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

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
