#pragma once
// Calls a command's run_<command>(args) in this process, as `ocplab <command>` would,
// and captures its exit code and what it prints (stdout and stderr apart).
#include <gtest/gtest.h>

#include <string>

#include "apps/commands.hpp"

namespace ocplab::testing {

struct CommandCall {
  int exit_code = -1;
  std::string out;  // stdout
  std::string err;  // stderr
};

/// run(args) with stdout and stderr captured (at the file descriptors: printf, std::cout
/// and a child process's output alike; stdout is then not a terminal).
template <class Args>
CommandCall call(int (*run)(const Args&), const Args& args) {
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  CommandCall c;
  c.exit_code = run(args);
  c.out = ::testing::internal::GetCapturedStdout();
  c.err = ::testing::internal::GetCapturedStderr();
  return c;
}

/// Bad input as the CLI reports it: exit code 2 and, on stderr, exactly one line
/// "ocplab: error: <field>: <reason>".
inline ::testing::AssertionResult IsBadInput(const CommandCall& c, const std::string& field) {
  const std::string prefix = "ocplab: error: " + field + ": ";
  if (c.exit_code != 2) {
    return ::testing::AssertionFailure() << "exit code " << c.exit_code << ", expected 2; stderr: " << c.err
                                         << "stdout: " << c.out;
  }
  if (c.err.rfind(prefix, 0) != 0) {
    return ::testing::AssertionFailure() << "stderr does not start with '" << prefix << "': " << c.err;
  }
  if (c.err.find('\n') != c.err.size() - 1) {
    return ::testing::AssertionFailure() << "stderr is not one line: " << c.err;
  }
  return ::testing::AssertionSuccess();
}

}  // namespace ocplab::testing
