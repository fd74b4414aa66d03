#pragma once
// Work items in forked child processes, `jobs` at a time: a crash (a signal, an
// abnormal exit) of one item is reported as a result instead of ending the
// caller.  Each child returns its output text through a pipe.  The caller must
// be single-threaded (fork).
#include <functional>
#include <string>

namespace ocplab::control {

struct ChildResult {
  int index = 0;
  bool crashed = false;  // killed by a signal, exited abnormally, or sent nothing
  std::string output;    // what the child's work returned
  std::string message;   // for a crash: "killed by signal 11", "exit code 3, no result"
};

/// Runs work(i) for i in [0, count) in children; on_done(result) in the parent as each ends.
/// Exceptions thrown by work() in a child count as crashes with their message.
void run_forked(int count, int jobs, const std::function<std::string(int)>& work,
                const std::function<void(const ChildResult&)>& on_done);

}  // namespace ocplab::control
