#pragma once
// Plans for `ocplab run`: solved once per distinct planning problem and cached.
//
// The cache key is a hash of everything the plan depends on (model section and
// parameters, horizon, initial state, goal, cost, bounds, obstacles, planner
// backend, transcription and options, and a format version); a change to any
// of them misses the cache.  Entries are directories <cache>/<name>-<key>/ with
// plan.csv and plan.json as `ocplab plan` writes them, written whole.
#include <string>

#include "backends/solver.hpp"
#include "core/ocp.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

/// The hex digest of the planning inputs of a scenario.
std::string plan_key(const problems::Scenario& scenario);

/// Reads a plan.csv for `model` (header names must match; the last row's inputs
/// repeat the last interval's and are dropped).  Throws ValidationError naming
/// the file, line and column.
core::Trajectory read_plan_csv(const std::string& path, const core::Model& model);

struct PlanCacheOptions {
  std::string directory = "results/.plan_cache";
  bool use_cache = true;  // false: always solve (and refresh the entry)
  bool progress = false;  // a progress line on the terminal
};

/// The plan of `scenario`: from the cache when present, else solved with the
/// scenario's planner (and stored when usable).  `hit` tells which.
backends::OcpResult cached_plan(const problems::Scenario& scenario, const PlanCacheOptions& options, bool* hit = nullptr);

}  // namespace ocplab::control
