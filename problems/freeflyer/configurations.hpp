#pragma once
// The thesis's configurations (Secs. 4.1, 5.2, 5.3), built from geometry.
#include <string>
#include <vector>

#include "problems/freeflyer/assembly.hpp"

namespace ocplab::problems::freeflyer {

/// One Space CoBot.
RigidAssembly single_configuration();
/// One Space CoBot carrying a 6 kg solid sphere of 0.1 m diameter whose CoM is
/// 0.2 m below the vehicle's CoM (Sec. 5.2).
RigidAssembly payload_configuration();
/// Two Space CoBots 0.8 m apart on y carrying a 6 kg, 0.5 x 0.8 x 0.1 m cuboid
/// whose CoM is 0.2 m below their plane (Sec. 5.3); 12 inputs.
RigidAssembly formation_configuration();
/// The formation's two Space CoBots without the payload, 0.8 m apart on y, as
/// one virtual rigid body: the planning model of the formation's approach phase
/// (Sec. 6.6.1), where both vehicles hold a common attitude and fixed offsets.
RigidAssembly pair_configuration();
/// "single" | "payload" | "formation"; throws core::ValidationError("configuration", ...).
RigidAssembly configuration_by_name(const std::string& name);
/// The bodies of a named configuration placed in its assembly frame, as
/// configuration_by_name (or pair_configuration for "pair") composes them;
/// throws core::ValidationError("configuration", ...) for an unknown name.
std::vector<Body> configuration_bodies(const std::string& name);
/// The names configuration_by_name accepts.
std::vector<std::string> configuration_names();

/// Formation flight without payload (Sec. 4.1.4): each member flies its own
/// single-vehicle model and tracks the formation's common point with its own
/// constant offset (formation body axes).
struct FormationMember {
  std::string name;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
};
struct FormationWithoutPayload {
  RigidAssembly vehicle;  // the model every member flies
  std::vector<FormationMember> members;
};
/// Two Space CoBots at -0.4 m and +0.4 m on y about the common point.
FormationWithoutPayload formation_without_payload();

}  // namespace ocplab::problems::freeflyer
