#pragma once
// Rigid assemblies: vehicles and payloads rigidly joined into one body.
//
// Bodies are placed in an assembly frame (any origin; axes become the body axes
// of the composite).  build() gives the composite mass, the CoM, the inertia
// about the CoM by the parallel-axis theorem (eqs. 4.16-4.19, 4.27-4.30), and
// each vehicle's actuation matrix about the composite CoM (eqs. 4.20-4.21,
// 4.31-4.33).  Any number of vehicles and payloads.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "problems/freeflyer/vehicle.hpp"

namespace ocplab::problems::freeflyer {

enum class ShapeKind { point, sphere, cuboid, cylinder, custom };

/// A homogeneous solid.  sphere: radius; cuboid: size = edge lengths along the
/// body x, y, z axes; cylinder: radius and length along body z; custom: the given
/// inertia about the CoM.
struct Shape {
  ShapeKind kind = ShapeKind::point;
  double radius = 0.0;
  double length = 0.0;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();

  static Shape point() { return {}; }
  static Shape sphere(double radius) { return {ShapeKind::sphere, radius}; }
  static Shape cuboid(const Eigen::Vector3d& size) { return {ShapeKind::cuboid, 0.0, 0.0, size}; }
  static Shape cylinder(double radius, double length) { return {ShapeKind::cylinder, radius, length}; }
  static Shape custom(const Eigen::Matrix3d& inertia) {
    return {ShapeKind::custom, 0.0, 0.0, Eigen::Vector3d::Zero(), inertia};
  }
};

/// Inertia of a homogeneous solid of the given mass about its CoM, body axes.
/// Throws core::ValidationError (prefix.shape...) on non-positive dimensions.
Eigen::Matrix3d shape_inertia(const Shape& shape, double mass, const std::string& prefix = "shape");

/// parallel_axis(J_G, m, r) = J_G + m (r^T r I - r r^T): inertia about a point at
/// -r from the CoM (r is the CoM's position relative to that point), eq. 4.16.
Eigen::Matrix3d parallel_axis(const Eigen::Matrix3d& inertia_com, double mass, const Eigen::Vector3d& r);

struct Body {
  std::string name;
  double mass = 0.0;
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();     // about its own CoM, its own axes
  Eigen::Vector3d position = Eigen::Vector3d::Zero();    // its CoM in the assembly frame
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // assembly frame <- body frame
  std::optional<VehicleDesign> vehicle;                  // set for vehicles
};

struct VehicleMount {
  std::string name;
  VehicleDesign design;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();  // c_off: vehicle CoM minus composite CoM (assembly axes)
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::MatrixXd actuation;  // 6 x rotors, force inputs, about the composite CoM (eq. 4.32)
  int first_input = 0;        // index of its first rotor in the assembly's input vector
};

struct RigidAssembly {
  double mass = 0.0;
  Eigen::Vector3d com = Eigen::Vector3d::Zero();       // in the assembly frame
  Eigen::Matrix3d inertia = Eigen::Matrix3d::Zero();   // about the CoM, assembly axes
  std::vector<Body> bodies;                            // positions relative to the composite CoM
  std::vector<VehicleMount> vehicles;
  Eigen::MatrixXd actuation;                           // 6 x nu: [A_1 ... A_k] (eq. 4.33)

  [[nodiscard]] int num_inputs() const { return static_cast<int>(actuation.cols()); }
  /// Index into bodies/vehicles by name; -1 if absent.
  [[nodiscard]] int vehicle_index(const std::string& name) const;
};

class AssemblyBuilder {
 public:
  AssemblyBuilder& add_vehicle(const std::string& name, const VehicleDesign& design,
                               const Eigen::Vector3d& position = Eigen::Vector3d::Zero(),
                               const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
  AssemblyBuilder& add_payload(const std::string& name, const Shape& shape, double mass,
                               const Eigen::Vector3d& position,
                               const Eigen::Matrix3d& rotation = Eigen::Matrix3d::Identity());
  AssemblyBuilder& add_body(const Body& body);

  /// Validates every body (errors name "bodies[i].field") and builds the composite.
  [[nodiscard]] RigidAssembly build() const;
  /// The bodies added so far, placed in the assembly frame (what build() composes).
  [[nodiscard]] const std::vector<Body>& bodies() const { return bodies_; }

 private:
  std::vector<Body> bodies_;
};

/// Composes already-placed bodies (positions and rotations in one frame).  Used by
/// the builder and by the plant when bodies attach.
RigidAssembly compose(const std::vector<Body>& bodies);

}  // namespace ocplab::problems::freeflyer
