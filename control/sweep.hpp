#pragma once
// `ocplab sweep` and `ocplab sweep-merge`: the cartesian grid of scenario
// overrides, one closed-loop run per point, a sweep.csv with a row per point;
// shards for several machines and their merge.
//
// A key is a scenario path (controller.N, controller.ts, controller.W_p,
// controller.qp_solver, planner.backend, simulation.delay, ...).  Overrides are
// applied to the scenario file as written (so a default that follows another
// key, such as W_pN following W_p, still follows it) and the result goes through
// the strict loader: an unknown key or a bad value is an error naming it.
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "control/shard.hpp"  // parse_shard: the points i with i % M == K - 1
#include "problems/scenario.hpp"

namespace ocplab::control {

struct SweepAxis {
  std::string key;
  std::vector<std::string> values;
};
using Overrides = std::vector<std::pair<std::string, std::string>>;

/// "key=v1,v2,..." -> an axis (a value may be a YAML list in brackets: "p=[0,1,5],[0,2,5]").
/// Throws ValidationError("--set", ...) for a malformed item or a repeated key.
std::vector<SweepAxis> parse_sets(const std::vector<std::string>& sets);
/// The grid, point-major with the last axis fastest: point i's overrides.
std::vector<Overrides> expand_grid(const std::vector<SweepAxis>& axes);

/// The scenario with the overrides applied to its text as written (base.source_yaml, or
/// its file), read back by the strict loader; base.file is kept (phases resolve next to
/// it).  Errors name "<field_prefix><key>: ..." (the CLI's "--set <key>"; the Python
/// module's plain key).
problems::Scenario apply_overrides(const problems::Scenario& base, const Overrides& overrides,
                                   const std::string& field_prefix = "--set ");

/// sweep.csv from the rows (one object per point: index, overrides, figures).
std::string sweep_csv(const std::vector<std::string>& keys, const std::vector<nlohmann::json>& rows);

/// Joins shard directories (each with sweep.csv and sweep.json): every point of
/// the grid exactly once, or a ValidationError naming the missing or repeated
/// point.  Returns the merged sweep.csv text; `info` receives the merged sweep.json.
std::string merge_sweeps(const std::vector<std::string>& dirs, nlohmann::json* info);

}  // namespace ocplab::control
