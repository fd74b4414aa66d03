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

}  // namespace ocplab::control
