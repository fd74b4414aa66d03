#pragma once
// Runs the ocplab binary (path injected by CMake as OCPLAB_CLI) with arguments and
// captures its exit code and output (stdout and stderr), for end-to-end tests.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <string>
#include <sys/wait.h>

namespace ocplab::testing {

struct CliRun {
  int exit_code;
  std::string output;  // stdout and stderr
};

/// Runs a shell command line and captures what it prints.
inline CliRun run_command(const std::string& cmd) {
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (pipe && fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = pipe ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

/// `prefix` goes before the binary (e.g. environment assignments "VAR=x "); without
/// `with_stderr` only stdout is captured.
inline CliRun run_cli(const std::string& args, const std::string& prefix = "", bool with_stderr = true) {
  return run_command(prefix + std::string(OCPLAB_CLI) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null"));
}

/// An empty directory `name` under the test's temporary directory (emptied if it exists); returns its path.
inline std::string fresh_directory(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/" + name;
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

/// Writes DIR/tiny.yaml: a single vehicle's set-point step of goal_y metres along y,
/// N = 10, with the given simulation keys (e.g. "duration: 2, delay: zero"); returns its path.
inline std::string write_setpoint_scenario(const std::string& dir, const std::string& goal_y,
                                           const std::string& simulation) {
  const std::string path = dir + "/tiny.yaml";
  FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return path;
  std::fprintf(f,
               "name: tiny\nmodel: {family: freeflyer, configuration: single}\n"
               "horizon: {knots: 21, dt: 0.1}\ninitial: {p: [0, 0, 5]}\ngoal: {p: [0, %s, 5]}\n"
               "cost: {weights: {p: 1, u: 1}}\ncontroller: {N: 10}\n"
               "simulation: {reference: setpoint, %s}\n",
               goal_y.c_str(), simulation.c_str());
  std::fclose(f);
  return path;
}

}  // namespace ocplab::testing
