#include "problems/freeflyer/configurations.hpp"

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {

RigidAssembly single_configuration() { return AssemblyBuilder().add_vehicle("cobot1", space_cobot()).build(); }

RigidAssembly payload_configuration() {
  return AssemblyBuilder()
      .add_vehicle("cobot1", space_cobot())
      .add_payload("sphere", Shape::sphere(0.05), 6.0, Eigen::Vector3d(0.0, 0.0, -0.2))
      .build();
}

RigidAssembly formation_configuration() {
  return AssemblyBuilder()
      .add_vehicle("cobot1", space_cobot(), Eigen::Vector3d(0.0, -0.4, 0.0))
      .add_vehicle("cobot2", space_cobot(), Eigen::Vector3d(0.0, 0.4, 0.0))
      .add_payload("cuboid", Shape::cuboid(Eigen::Vector3d(0.5, 0.8, 0.1)), 6.0, Eigen::Vector3d(0.0, 0.0, -0.2))
      .build();
}

RigidAssembly pair_configuration() {
  return AssemblyBuilder()
      .add_vehicle("cobot1", space_cobot(), Eigen::Vector3d(0.0, -0.4, 0.0))
      .add_vehicle("cobot2", space_cobot(), Eigen::Vector3d(0.0, 0.4, 0.0))
      .build();
}

std::vector<std::string> configuration_names() { return {"single", "payload", "formation"}; }

RigidAssembly configuration_by_name(const std::string& name) {
  if (name == "single") return single_configuration();
  if (name == "payload") return payload_configuration();
  if (name == "formation") return formation_configuration();
  throw core::ValidationError("configuration", "unknown configuration '" + name +
                                                   "' (expected single, payload or formation)");
}

FormationWithoutPayload formation_without_payload() {
  FormationWithoutPayload f;
  f.vehicle = single_configuration();
  f.members = {{"cobot1", Eigen::Vector3d(0.0, -0.4, 0.0)}, {"cobot2", Eigen::Vector3d(0.0, 0.4, 0.0)}};
  return f;
}

}  // namespace ocplab::problems::freeflyer
