#include "problems/freeflyer/configurations.hpp"

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {

namespace {

AssemblyBuilder single_builder() {
  AssemblyBuilder b;
  b.add_vehicle("cobot1", space_cobot());
  return b;
}

AssemblyBuilder payload_builder() {
  AssemblyBuilder b;
  b.add_vehicle("cobot1", space_cobot())
      .add_payload("sphere", Shape::sphere(0.05), 6.0, Eigen::Vector3d(0.0, 0.0, -0.2));
  return b;
}

AssemblyBuilder pair_builder() {
  AssemblyBuilder b;
  b.add_vehicle("cobot1", space_cobot(), Eigen::Vector3d(0.0, -0.4, 0.0))
      .add_vehicle("cobot2", space_cobot(), Eigen::Vector3d(0.0, 0.4, 0.0));
  return b;
}

AssemblyBuilder formation_builder() {
  AssemblyBuilder b = pair_builder();
  b.add_payload("cuboid", Shape::cuboid(Eigen::Vector3d(0.5, 0.8, 0.1)), 6.0, Eigen::Vector3d(0.0, 0.0, -0.2));
  return b;
}

AssemblyBuilder builder_by_name(const std::string& name, bool with_pair) {
  if (name == "single") return single_builder();
  if (name == "payload") return payload_builder();
  if (name == "formation") return formation_builder();
  if (with_pair && name == "pair") return pair_builder();
  throw core::ValidationError("configuration", "unknown configuration '" + name + "' (expected single, payload" +
                                                   (with_pair ? ", formation or pair)" : " or formation)"));
}

}  // namespace

RigidAssembly single_configuration() { return single_builder().build(); }
RigidAssembly payload_configuration() { return payload_builder().build(); }
RigidAssembly formation_configuration() { return formation_builder().build(); }
RigidAssembly pair_configuration() { return pair_builder().build(); }

std::vector<Body> configuration_bodies(const std::string& name) { return builder_by_name(name, true).bodies(); }

std::vector<std::string> configuration_names() { return {"single", "payload", "formation"}; }

RigidAssembly configuration_by_name(const std::string& name) { return builder_by_name(name, false).build(); }

FormationWithoutPayload formation_without_payload() {
  FormationWithoutPayload f;
  f.vehicle = single_configuration();
  f.members = {{"cobot1", Eigen::Vector3d(0.0, -0.4, 0.0)}, {"cobot2", Eigen::Vector3d(0.0, 0.4, 0.0)}};
  return f;
}

}  // namespace ocplab::problems::freeflyer
