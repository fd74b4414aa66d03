#pragma once
// Runs the ocplab binary (path injected by CMake as OCPLAB_CLI) with arguments and
// captures its exit code and output (stdout and stderr), for end-to-end tests.
#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace ocplab::testing {

struct CliRun {
  int exit_code;
  std::string output;  // stdout and stderr
};

/// `prefix` goes before the binary (e.g. environment assignments "VAR=x "); without
/// `with_stderr` only stdout is captured.
inline CliRun run_cli(const std::string& args, const std::string& prefix = "", bool with_stderr = true) {
  const std::string cmd = prefix + std::string(OCPLAB_CLI) + " " + args + (with_stderr ? " 2>&1" : " 2>/dev/null");
  FILE* pipe = popen(cmd.c_str(), "r");
  std::string out;
  std::array<char, 4096> buf{};
  while (pipe && fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  const int status = pipe ? pclose(pipe) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

}  // namespace ocplab::testing
