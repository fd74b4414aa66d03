#include "problems/freeflyer/assembly.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <functional>

#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"

namespace ocplab::problems::freeflyer {
namespace {

std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::ValidationError& e) {
    return e.field();
  }
  return "<no error>";
}

TEST(Assembly, ShapeInertiasMatchClosedForms) {
  EXPECT_NEAR(shape_inertia(Shape::sphere(0.05), 6.0)(1, 1), 0.006, 1e-15);
  const Eigen::Matrix3d c = shape_inertia(Shape::cuboid({0.5, 0.8, 0.1}), 6.0);
  EXPECT_NEAR(c(0, 0), 6.0 * (0.64 + 0.01) / 12, 1e-15);
  EXPECT_NEAR(c(1, 1), 6.0 * (0.25 + 0.01) / 12, 1e-15);
  EXPECT_NEAR(c(2, 2), 6.0 * (0.25 + 0.64) / 12, 1e-15);
  const Eigen::Matrix3d y = shape_inertia(Shape::cylinder(0.1, 0.4), 2.0);
  EXPECT_NEAR(y(2, 2), 0.01, 1e-15);
  EXPECT_NEAR(y(0, 0), 2.0 * (0.03 + 0.16) / 12, 1e-15);
}

TEST(Assembly, CompositeIsIndependentOfTheAssemblyFrameOrigin) {
  const Eigen::Vector3d shift(1.0, -2.0, 0.5);
  const RigidAssembly a = formation_configuration();
  const RigidAssembly b = AssemblyBuilder()
                              .add_vehicle("cobot1", space_cobot(), Eigen::Vector3d(0.0, -0.4, 0.0) + shift)
                              .add_vehicle("cobot2", space_cobot(), Eigen::Vector3d(0.0, 0.4, 0.0) + shift)
                              .add_payload("cuboid", Shape::cuboid({0.5, 0.8, 0.1}), 6.0,
                                           Eigen::Vector3d(0.0, 0.0, -0.2) + shift)
                              .build();
  EXPECT_NEAR(a.mass, b.mass, 1e-14);
  EXPECT_LT((b.com - a.com - shift).norm(), 1e-14);
  EXPECT_LT((a.inertia - b.inertia).norm(), 1e-13);
  EXPECT_LT((a.actuation - b.actuation).norm(), 1e-13);
}

TEST(Assembly, InertiaAboutCoMEqualsPointCloudSecondMoment) {
  // Independent check: sample each body as 6 point masses with the same inertia.
  const RigidAssembly a = payload_configuration();
  Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
  for (const Body& b : a.bodies) {
    // Six points at +-s_k on each principal axis reproduce a diagonal inertia diag(I).
    const Eigen::Vector3d i = b.inertia.diagonal();
    const double tr = i.sum() / 2.0;
    for (int k = 0; k < 3; ++k) {
      const double s2 = (tr - i[k]) / (b.mass / 3.0);  // m/6 at +-s: sum of m/3 s^2 along axis k
      for (double sign : {-1.0, 1.0}) {
        Eigen::Vector3d r = b.position;
        r[k] += sign * std::sqrt(std::max(0.0, s2));
        j += (b.mass / 6.0) * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
      }
    }
  }
  EXPECT_LT((j - a.inertia).norm(), 1e-12);
}

TEST(Assembly, WrenchOfActuationIsAboutTheCompositeCoM) {
  // A pure force through the composite CoM must produce no moment: find u with
  // A u = [F; 0] and check the moment of the thrust vectors about the CoM vanishes.
  const RigidAssembly a = payload_configuration();
  const Eigen::VectorXd target = (Eigen::VectorXd(6) << 0.3, -0.1, 0.2, 0, 0, 0).finished();
  const Eigen::VectorXd u = a.actuation.colPivHouseholderQr().solve(target);
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  const VehicleMount& m = a.vehicles[0];
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d f = u[i] * m.design.rotors[i].axis;
    moment += (m.offset + m.design.rotors[i].position).cross(f) - m.design.rotors[i].spin * m.design.k2_over_k1 * f;
  }
  EXPECT_LT(moment.norm(), 1e-12);
}

TEST(Assembly, AnyNumberOfVehiclesAndPayloads) {
  AssemblyBuilder b;
  for (int k = 0; k < 4; ++k) {
    const double ang = k * M_PI / 2;
    b.add_vehicle("v" + std::to_string(k), space_cobot(), Eigen::Vector3d(std::cos(ang), std::sin(ang), 0.0),
                  Eigen::AngleAxisd(ang, Eigen::Vector3d::UnitZ()).toRotationMatrix());
  }
  b.add_payload("box", Shape::cuboid({1.0, 1.0, 0.2}), 3.0, Eigen::Vector3d(0, 0, -0.3));
  b.add_payload("point", Shape::point(), 0.5, Eigen::Vector3d(0.2, 0.1, 0.0));
  const RigidAssembly a = b.build();
  EXPECT_EQ(a.num_inputs(), 24);
  EXPECT_EQ(a.vehicles.size(), 4u);
  EXPECT_EQ(a.vehicles[3].first_input, 18);
  EXPECT_NEAR(a.mass, 4 * 6.047 + 3.5, 1e-12);
  // Rotated mounts: rotor axes rotate with the vehicle.
  EXPECT_LT((a.vehicles[1].actuation.col(0).head<3>() -
             Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()) * space_cobot().rotors[0].axis)
                .norm(),
            1e-14);
}

TEST(Assembly, BadBodiesAreRejectedWithTheFieldNamed) {
  EXPECT_EQ(field_of([] { (void)AssemblyBuilder().build(); }), "bodies");
  EXPECT_EQ(field_of([] { AssemblyBuilder().add_payload("p", Shape::sphere(0.1), -1.0, {0, 0, 0}); }),
            "bodies[0].mass");
  EXPECT_EQ(field_of([] { AssemblyBuilder().add_payload("p", Shape::sphere(-0.1), 1.0, {0, 0, 0}); }),
            "bodies[0].shape.radius");
  EXPECT_EQ(field_of([] {
              VehicleDesign v = space_cobot();
              v.inertia(0, 0) = -1.0;
              (void)AssemblyBuilder().add_vehicle("a", space_cobot()).add_vehicle("b", v, {1, 0, 0}).build();
            }),
            "bodies[1].vehicle.inertia");
  EXPECT_EQ(field_of([] {
              (void)AssemblyBuilder().add_vehicle("a", space_cobot()).add_vehicle("a", space_cobot(), {1, 0, 0}).build();
            }),
            "bodies[1].name");
  EXPECT_EQ(field_of([] {
              (void)AssemblyBuilder()
                  .add_vehicle("a", space_cobot(), Eigen::Vector3d(0, NAN, 0))
                  .build();
            }),
            "bodies[0].position[1]");
  EXPECT_EQ(field_of([] {
              Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
              r(0, 0) = 2.0;
              (void)AssemblyBuilder().add_vehicle("a", space_cobot(), {0, 0, 0}, r).build();
            }),
            "bodies[0].rotation");
  EXPECT_EQ(field_of([] { (void)configuration_by_name("triple"); }), "configuration");
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
