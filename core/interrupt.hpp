#pragma once
// Stopping a long computation from outside (Ctrl-C in the Python module).  The embedding
// program installs a check; the long loops call interruption_point() once per
// iteration (an ALTRO or Ipopt iteration, a closed-loop tick, a finished or interrupted
// wait of the process pool), and the check throws core::Interrupted to unwind the solve,
// run, sweep or campaign to its caller.  Without a check (the CLI) a point costs one
// atomic load.
//
// Interrupted deliberately does not derive from std::exception: the handlers that turn
// failures into a status (OcpSolver::solve, the closed loop) catch std::exception and
// let it through.  Code that must catch everything (callbacks called from C libraries,
// such as Ipopt's) catches it first, stops the library and rethrows after it returned.
#include <atomic>

namespace ocplab::core {

struct Interrupted {};

using InterruptCheck = void (*)();
/// Installs the check (nullptr: none); returns the previous one.  Process-wide.
InterruptCheck set_interrupt_check(InterruptCheck check);
/// Calls the installed check, which may throw Interrupted.  In a thread with its own
/// stop flag (below) it throws Interrupted when the flag is set instead, and never
/// calls the process-wide check (which belongs to the thread that installed it).
void interruption_point();

/// The calling thread's stop flag (nullptr: none), e.g. an in-flight planner's, which
/// its owner sets to stop the solve at the next iteration.
void set_thread_stop_flag(const std::atomic<bool>* flag);

}  // namespace ocplab::core
