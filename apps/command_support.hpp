#pragma once
// Shared plumbing of the subcommands: error reporting and exit codes.
#include <exception>
#include <iostream>

#include "core/validation.hpp"

namespace ocplab::apps {

/// Records the exit code of the subcommand that ran.
void set_exit_code(int code);

/// Runs a command body; a ValidationError (bad input, message names the field)
/// exits 2, any other exception exits 1, both with one "ocplab: error:" line.
template <class Body>
void run_guarded(Body&& body) {
  try {
    set_exit_code(body());
  } catch (const core::ValidationError& e) {
    std::cerr << "ocplab: error: " << e.what() << "\n";
    set_exit_code(2);
  } catch (const std::exception& e) {
    std::cerr << "ocplab: error: " << e.what() << "\n";
    set_exit_code(1);
  }
}

}  // namespace ocplab::apps
