#pragma once
// JSON description of a rigid assembly: the keys of `ocplab model --json`.
#include <nlohmann/json.hpp>

#include "problems/freeflyer/assembly.hpp"

namespace ocplab::problems::freeflyer {

/// "mass", "com", "inertia" (rows), "lambda_rpm", "k2_over_k1",
/// "vehicles": [{"name", "offset", "lambda_rpm", "actuation" (rows Fx Fy Fz Mx My Mz, columns rotors)}],
/// "bodies": [{"name", "mass", "position"}].
nlohmann::json assembly_json(const RigidAssembly& assembly);

}  // namespace ocplab::problems::freeflyer
