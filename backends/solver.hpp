#pragma once
// The one solver interface of every OCP backend (DESIGN.md "Solver interface"):
// a registry creates backends by id from text options, a backend says which
// OCP features it supports, and the non-virtual solve() validates, times and
// turns exceptions into statuses before calling the backend's do_solve().
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "backends/nlp_summary.hpp"
#include "core/ocp.hpp"

namespace ocplab::backends {

/// Backend options as a scenario or the command line gives them: key and text
/// value, parsed and validated by the backend (errors name "<prefix>.<key>").
using OptionMap = std::vector<std::pair<std::string, std::string>>;

struct SolverConfig {
  /// For NLP backends; "" = the backend's default (multiple_shooting for ipopt,
  /// single_shooting for nlopt-slsqp).
  std::string transcription{};
  OptionMap options{};
  std::string option_prefix = "planner.options";     // field path used in error messages
  /// Called after every iteration of iterative backends (progress display); may be empty.
  std::function<void(const IterationRecord&)> progress{};
};

struct Support {
  bool ok = true;
  std::string explanation;  // why not, when !ok
};

struct OcpResult {
  NlpSummary summary;            // status, iterations, cost, c_max, kkt, times, iteration log
  core::Trajectory trajectory;   // the returned (or last) iterate
  NlpSolution nlp;               // raw primal/dual vectors, for warm starts of the same backend
  std::string transcription;     // "" for backends that do not transcribe
};

class OcpSolver {
 public:
  virtual ~OcpSolver() = default;
  [[nodiscard]] virtual std::string id() const = 0;
  [[nodiscard]] virtual bool available() const { return true; }
  /// Whether this backend handles every feature of the OCP, and if not, why.
  [[nodiscard]] virtual Support supports(const core::Ocp& ocp) const;
  /// Whether soft constraints (core::SoftPenalty on path constraints or state
  /// bounds) are priced as such; solve() refuses an OCP with them otherwise,
  /// rather than treating them as hard.
  [[nodiscard]] virtual bool handles_soft_constraints() const { return false; }
  /// The transcription this backend solves, canonical name (config.transcription or its
  /// default); "" for backends that work on the stage-wise OCP and ignore it (rti, altro).
  [[nodiscard]] virtual std::string transcription() const { return ""; }

  /// Validates the OCP (a ValidationError becomes status invalid_input with the
  /// message), checks support, solves from `guess` (x: nx x (N+1), u: nu x N),
  /// warm-starting from `warm` when it came from this backend and fits.
  /// Never throws for a bad problem; solve_time_s covers the whole call.
  OcpResult solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm = nullptr);

 protected:
  virtual OcpResult do_solve(const core::Ocp& ocp, const core::Trajectory& guess, const OcpResult* warm) = 0;
};

/// Creates a backend: "ipopt", "rti" (the RTI-SQP iterated to convergence), "altro" or
/// "nlopt-slsqp" (NLopt's SLSQP on the condensed NLP, for small problems).  Throws
/// core::ValidationError naming "backend" or the offending option.
std::unique_ptr<OcpSolver> make_solver(const std::string& id, const SolverConfig& config = {});
std::vector<std::string> solver_ids();

}  // namespace ocplab::backends
