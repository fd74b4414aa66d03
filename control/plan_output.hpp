#pragma once
// The files of `ocplab plan`: plan.csv (t, every state, every input per knot)
// and plan.json (status and solver figures).
#include <nlohmann/json.hpp>
#include <string>

#include "backends/solver.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

/// A JSON number, or null for NaN and infinities (JSON has no such numbers).
nlohmann::json finite_or_null(double v);

/// CSV with header "t,<state names>,<input names>", one row per knot.  Inputs
/// are held over [t_k, t_k+1); the last row repeats the last interval's input.
std::string plan_csv(const core::Model& model, const core::Trajectory& trajectory);

/// plan.json: "status", "message", "backend", "transcription", "iterations",
/// "cost", "c_max", "kkt", "solve_time_s", "knots", "dt", "scenario",
/// "min_obstacle_clearance_m" (null without obstacles), "state_names",
/// "input_names", "iterations_log" (objective, primal and dual infeasibility per iteration).
nlohmann::json plan_json(const problems::Scenario& scenario, const core::Ocp& ocp, const backends::OcpResult& result);

/// The solver configuration of `ocplab plan`: backend "" or the scenario's planner.backend
/// gets the scenario's transcription and options; another backend its own defaults
/// (nlopt-slsqp: single shooting).  A non-empty `transcription` overrides either.
backends::SolverConfig planner_config(const problems::Scenario& scenario, const std::string& backend,
                                      const std::string& transcription);

/// warm_start.json: what a later solve of the same problem by the same backend starts from
/// (`ocplab plan --warm-start DIR`): "backend", "transcription", "knots", "nx", "nu" and the
/// result's NLP vectors in the backend's own layout, "z", "lambda", "z_lower_multipliers",
/// "z_upper_multipliers" (ALTRO: its multipliers, then its final penalty, in "lambda").
nlohmann::json warm_start_json(const core::Ocp& ocp, const backends::OcpResult& result);

/// A previous plan directory as a warm start of `ocp`: DIR/plan.csv (read_guess_csv against
/// `grid`) as the trajectory, DIR/warm_start.json's vectors as its NLP solution.  Throws
/// ValidationError("--warm-start", ...) naming the file and what does not fit (missing file,
/// knots, nx, nu, another backend than `backend`).  The backend itself checks the vectors'
/// sizes and falls back to the trajectory alone when they do not fit.
backends::OcpResult read_warm_start(const std::string& dir, const core::Ocp& ocp, const core::Trajectory& grid,
                                    const std::string& backend);

/// The directory of `ocplab plan`: plan.json always (it carries the status), plan.csv and
/// warm_start.json only for a usable plan (success and every knot; stale ones are removed,
/// so no trajectory file outlives a failed solve).  Returns whether plan.csv was written.
bool write_plan_directory(const std::string& dir, const problems::Scenario& scenario, const core::Ocp& ocp,
                          const backends::OcpResult& result);

}  // namespace ocplab::control
