// End-to-end checks of the ocplab binary (path injected by CMake as OCPLAB_CLI).
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <sys/wait.h>

namespace {

struct Run {
  int exit_code;
  std::string output;  // stdout and stderr
};

Run run(const std::string& args) {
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
    const Run r = run(std::string("model ") + config + " --json");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    const auto j = nlohmann::json::parse(r.output);
    for (const char* key : {"mass", "com", "inertia", "lambda_rpm", "vehicles"}) EXPECT_TRUE(j.contains(key)) << key;
    for (const auto& v : j["vehicles"]) {
      for (const char* key : {"name", "offset", "actuation"}) EXPECT_TRUE(v.contains(key)) << key;
    }
  }
}

TEST(Cli, UnknownConfigurationIsABadInputError) {
  const Run r = run("model triple");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.output.find("configuration: unknown configuration 'triple'"), std::string::npos) << r.output;
}

TEST(Cli, HelpListsSubcommands) {
  const Run r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.output.find("model"), std::string::npos);
  EXPECT_NE(r.output.find("verify-plant"), std::string::npos);
}

}  // namespace
