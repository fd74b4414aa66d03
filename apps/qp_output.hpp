#pragma once
// The output of `ocplab qp`: a one-line summary, its JSON form, and the full
// solution file (--out).
#include <nlohmann/json.hpp>
#include <string>

#include "backends/qp/ocp_qp.hpp"

namespace ocplab::apps {

/// What one replayed QP solve produced.
struct QpReplay {
  std::string solver;  // "structured" | "condensed"
  qp::QpStats stats;
  qp::OcpQpSolution solution;
  double solve_time_s = 0.0;  // wall time of QpSolver::solve (setup excluded)
};

/// "structured: success (converged), 7 iterations, objective ..., kkt stationarity ...
/// equality ... inequality ... complementarity ..., u0 [...]" (no newline).
std::string qp_replay_text(const QpReplay& r);

/// {"solver", "status", "message", "iterations", "objective",
///  "kkt": {"stationarity", "equality", "inequality", "complementarity"},
///  "u0": [...], "solve_time_s"}.  A NaN is the string "nan" (as in QP dumps).
nlohmann::json qp_replay_json(const QpReplay& r);

/// The summary of qp_replay_json plus the solution, per stage:
/// "horizon", "x" (N + 1 vectors of nx_k), "u" (N + 1 vectors of nu_k; u_N is
/// empty), "pi" (N vectors of nx_{k+1}), and the multipliers (>= 0) "lam_lbx",
/// "lam_ubx", "lam_lbu", "lam_ubu", "lam_lg", "lam_ug" (N + 1 vectors each).
nlohmann::json qp_solution_json(const QpReplay& r);

/// Solves `problem` with "structured" or "condensed" (else ValidationError(solver_field));
/// the condensed solver needs uniform dimensions (ValidationError naming `name`'s stage).
QpReplay replay_qp(const qp::OcpQp& problem, const std::string& solver, const std::string& name,
                   const std::string& solver_field);

}  // namespace ocplab::apps
