#include "problems/freeflyer/assembly_spec.hpp"

#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"

namespace ocplab::problems::freeflyer {
namespace {

nlohmann::json matrix_rows(const Eigen::Matrix3d& m) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rows.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return rows;
}

Eigen::Matrix3d matrix_from(const nlohmann::json& rows) {
  Eigen::Matrix3d m;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) m(r, c) = rows.at(static_cast<std::size_t>(r)).at(static_cast<std::size_t>(c)).get<double>();
  }
  return m;
}

VehicleDesign design_by_name(const std::string& name) {
  const VehicleDesign cobot = space_cobot();
  if (name == cobot.name) return cobot;
  throw core::ValidationError("model.assembly", "unknown vehicle design '" + name + "' (expected " + cobot.name + ")");
}

}  // namespace

std::string assembly_role(const std::vector<Body>& bodies) {
  std::size_t vehicles = 0;
  for (const Body& b : bodies) vehicles += b.vehicle ? 1 : 0;
  const bool payloads = vehicles < bodies.size();
  if (vehicles == 1) return payloads ? "payload" : "single";
  return payloads ? "formation" : "pair";
}

nlohmann::json bodies_json(const std::vector<Body>& bodies) {
  nlohmann::json out = nlohmann::json::array();
  for (const Body& b : bodies) {
    nlohmann::json j;
    j["name"] = b.name;
    if (b.vehicle) {
      j["vehicle"] = b.vehicle->name;
    } else {
      j["mass"] = b.mass;
      j["inertia"] = matrix_rows(b.inertia);
    }
    j["position"] = {b.position.x(), b.position.y(), b.position.z()};
    j["rotation"] = matrix_rows(b.rotation);
    out.push_back(std::move(j));
  }
  return out;
}

std::vector<Body> bodies_from_json(const nlohmann::json& bodies) {
  std::vector<Body> out;
  for (const nlohmann::json& j : bodies) {
    Body b;
    b.name = j.at("name").get<std::string>();
    if (j.contains("vehicle")) {
      b.vehicle = design_by_name(j.at("vehicle").get<std::string>());
      b.mass = b.vehicle->mass;
      b.inertia = b.vehicle->inertia;
    } else {
      b.mass = j.at("mass").get<double>();
      b.inertia = matrix_from(j.at("inertia"));
    }
    const nlohmann::json& p = j.at("position");
    b.position = Eigen::Vector3d(p.at(0).get<double>(), p.at(1).get<double>(), p.at(2).get<double>());
    b.rotation = matrix_from(j.at("rotation"));
    out.push_back(std::move(b));
  }
  return out;
}

std::vector<Body> assembly_bodies_of(const nlohmann::json& properties) {
  if (properties.contains("assembly")) return bodies_from_json(properties.at("assembly"));
  if (!properties.contains("configuration")) {
    throw core::ValidationError("model", "the free-flyer model has neither an assembly nor a configuration");
  }
  return configuration_bodies(properties.at("configuration").get<std::string>());
}

RigidAssembly assembly_of(const nlohmann::json& properties) {
  if (properties.contains("assembly")) return compose(bodies_from_json(properties.at("assembly")));
  const std::string name = properties.contains("configuration") ? properties.at("configuration").get<std::string>() : "";
  return name == "pair" ? pair_configuration() : configuration_by_name(name);
}

}  // namespace ocplab::problems::freeflyer
