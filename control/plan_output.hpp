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

/// The directory of `ocplab plan`: plan.json always (it carries the status), plan.csv only
/// for a usable plan (success and every knot; a stale one is removed, so no trajectory
/// file outlives a failed solve).  Returns whether plan.csv was written.
bool write_plan_directory(const std::string& dir, const problems::Scenario& scenario, const core::Ocp& ocp,
                          const backends::OcpResult& result);

}  // namespace ocplab::control
