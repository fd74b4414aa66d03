#pragma once
// A scenario's free-flyer assembly: a named configuration (single, payload,
// formation, pair) or the bodies written out under model.assembly, carried in the
// model's properties so that the flight rebuilds the same assembly the model has.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "problems/freeflyer/assembly.hpp"

namespace ocplab::problems::freeflyer {

/// The flight's case of an assembly: "single" (one vehicle), "payload" (one vehicle
/// and payloads), "formation" (several vehicles and payloads: one rigid body),
/// "pair" (several vehicles without payload: the approach, each vehicle flies free).
std::string assembly_role(const std::vector<Body>& bodies);

/// The bodies as JSON (the model property "assembly"): per body its name, "vehicle"
/// (the design's name) or mass and inertia, position and rotation (rows), all exact.
nlohmann::json bodies_json(const std::vector<Body>& bodies);
/// The inverse of bodies_json (vehicles get their design back by name).
std::vector<Body> bodies_from_json(const nlohmann::json& bodies);

/// The assembly of a freeflyer model's properties: compose(bodies of "assembly")
/// when written out, the named configuration otherwise.
RigidAssembly assembly_of(const nlohmann::json& properties);
/// The bodies (assembly frame) of a freeflyer model's properties.
std::vector<Body> assembly_bodies_of(const nlohmann::json& properties);

}  // namespace ocplab::problems::freeflyer
