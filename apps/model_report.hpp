#pragma once
// `ocplab model`: the derived physical model of a configuration, as text or JSON.
#include <nlohmann/json.hpp>
#include <string>

#include "problems/freeflyer/assembly.hpp"
#include "problems/scenario.hpp"

namespace ocplab::apps {

/// JSON keys: "mass", "com", "inertia" (rows), "lambda_rpm", "k2_over_k1",
/// "vehicles": [{"name", "offset", "actuation" (rows Fx Fy Fz Mx My Mz, columns rotors)}],
/// "bodies": [{"name", "mass", "position"}].
nlohmann::json model_json(const std::string& configuration, const problems::freeflyer::RigidAssembly& assembly);
/// The same for humans.
std::string model_text(const std::string& configuration, const problems::freeflyer::RigidAssembly& assembly);

/// The model of a scenario: "scenario", "family", "nx", "nu", "np", "state_groups"
/// [{"name", "offset", "size", "kind"}], "state_names", "input_names",
/// "clearance_radius" and the family's "properties" (for freeflyer: the keys of model_json).
nlohmann::json scenario_model_json(const problems::Scenario& scenario);

/// What `ocplab model NAME` prints: a configuration (single, payload, formation, pair)
/// or a scenario's model (file or shipped name); ValidationError("configuration") else.
struct ModelDescription {
  nlohmann::json json;  // --json
  std::string text;     // the table without --json
};
ModelDescription describe_model(const std::string& configuration);
/// The same for humans.
std::string scenario_model_text(const nlohmann::json& description);

}  // namespace ocplab::apps
