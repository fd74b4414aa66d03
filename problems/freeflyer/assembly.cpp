#include "problems/freeflyer/assembly.hpp"

#include <Eigen/Geometry>
#include <set>

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {

Eigen::Matrix3d shape_inertia(const Shape& shape, double mass, const std::string& prefix) {
  switch (shape.kind) {
    case ShapeKind::point:
      return Eigen::Matrix3d::Zero();
    case ShapeKind::sphere: {
      core::require_positive(prefix + ".radius", shape.radius);
      return Eigen::Matrix3d::Identity() * (0.4 * mass * shape.radius * shape.radius);
    }
    case ShapeKind::cuboid: {
      for (int k = 0; k < 3; ++k) core::require_positive(prefix + ".size[" + std::to_string(k) + "]", shape.size[k]);
      const Eigen::Vector3d s2 = shape.size.cwiseProduct(shape.size);
      return Eigen::Vector3d(s2.y() + s2.z(), s2.x() + s2.z(), s2.x() + s2.y()).asDiagonal() * (mass / 12.0);
    }
    case ShapeKind::cylinder: {
      core::require_positive(prefix + ".radius", shape.radius);
      core::require_positive(prefix + ".length", shape.length);
      const double lateral = mass * (3.0 * shape.radius * shape.radius + shape.length * shape.length) / 12.0;
      return Eigen::Vector3d(lateral, lateral, 0.5 * mass * shape.radius * shape.radius).asDiagonal();
    }
    case ShapeKind::custom:
      core::require_spd(prefix + ".inertia", shape.inertia);
      return shape.inertia;
  }
  throw core::ValidationError(prefix + ".kind", "unknown shape");
}

Eigen::Matrix3d parallel_axis(const Eigen::Matrix3d& inertia_com, double mass, const Eigen::Vector3d& r) {
  return inertia_com + mass * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
}

int RigidAssembly::vehicle_index(const std::string& name) const {
  for (std::size_t i = 0; i < vehicles.size(); ++i) {
    if (vehicles[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

AssemblyBuilder& AssemblyBuilder::add_vehicle(const std::string& name, const VehicleDesign& design,
                                              const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation) {
  Body b;
  b.name = name;
  b.mass = design.mass;
  b.inertia = design.inertia;
  b.position = position;
  b.rotation = rotation;
  b.vehicle = design;
  bodies_.push_back(std::move(b));
  return *this;
}

AssemblyBuilder& AssemblyBuilder::add_payload(const std::string& name, const Shape& shape, double mass,
                                              const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation) {
  const std::string prefix = "bodies[" + std::to_string(bodies_.size()) + "]";
  core::require_positive(prefix + ".mass", mass);
  Body b;
  b.name = name;
  b.mass = mass;
  b.inertia = shape_inertia(shape, mass, prefix + ".shape");
  b.position = position;
  b.rotation = rotation;
  bodies_.push_back(std::move(b));
  return *this;
}

AssemblyBuilder& AssemblyBuilder::add_body(const Body& body) {
  bodies_.push_back(body);
  return *this;
}

RigidAssembly AssemblyBuilder::build() const { return compose(bodies_); }

RigidAssembly compose(const std::vector<Body>& bodies) {
  if (bodies.empty()) throw core::ValidationError("bodies", "an assembly needs at least one body");
  std::set<std::string> names;
  for (std::size_t i = 0; i < bodies.size(); ++i) {
    const Body& b = bodies[i];
    const std::string prefix = "bodies[" + std::to_string(i) + "]";
    if (b.name.empty()) throw core::ValidationError(prefix + ".name", "must not be empty");
    if (!names.insert(b.name).second) throw core::ValidationError(prefix + ".name", "duplicate name '" + b.name + "'");
    core::require_positive(prefix + ".mass", b.mass);
    core::require_finite(prefix + ".position", b.position);
    core::require_rotation(prefix + ".rotation", b.rotation);
    if (b.vehicle) b.vehicle->validate(prefix + ".vehicle");
    // A point mass (zero inertia) is allowed for payloads; the composite is checked below.
    if (!b.inertia.isZero(0.0)) core::require_spd(prefix + ".inertia", b.inertia);
  }

  RigidAssembly a;
  for (const Body& b : bodies) {
    a.mass += b.mass;
    a.com += b.mass * b.position;
  }
  a.com /= a.mass;

  int next_input = 0;
  for (const Body& b : bodies) {
    Body placed = b;
    placed.position = b.position - a.com;
    a.inertia += parallel_axis(b.rotation * b.inertia * b.rotation.transpose(), b.mass, placed.position);
    if (b.vehicle) {
      VehicleMount m;
      m.name = b.name;
      m.design = *b.vehicle;
      m.offset = placed.position;
      m.rotation = b.rotation;
      m.actuation = actuation_matrix(*b.vehicle, m.offset, m.rotation);
      m.first_input = next_input;
      next_input += static_cast<int>(m.actuation.cols());
      a.vehicles.push_back(std::move(m));
    }
    a.bodies.push_back(std::move(placed));
  }
  core::require_spd("inertia (composite)", a.inertia);

  a.actuation.resize(6, next_input);
  for (const VehicleMount& m : a.vehicles) a.actuation.middleCols(m.first_input, m.actuation.cols()) = m.actuation;
  return a;
}

}  // namespace ocplab::problems::freeflyer
