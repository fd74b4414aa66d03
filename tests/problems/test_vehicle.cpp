#include "problems/freeflyer/vehicle.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "core/validation.hpp"

namespace ocplab::problems::freeflyer {
namespace {

TEST(Vehicle, RpmForceConversionRoundTripsWithSign) {
  const double lambda = space_cobot().lambda_rpm;
  for (double rpm : {-10000.0, -2500.0, 0.0, 1.0, 7320.5}) {
    const double f = rpm_to_force(rpm, lambda);
    EXPECT_EQ(f < 0, rpm < 0);
    EXPECT_NEAR(force_to_rpm(f, lambda), rpm, 1e-9 * std::max(1.0, std::abs(rpm)));
  }
  // 10000 rpm gives the +-0.9428 N force bound of eq. 5.24.
  EXPECT_NEAR(rpm_to_force(10000.0, lambda), 0.94284, 1e-5);
}

TEST(Vehicle, K1ReproducesItsOwnMeasurement) {
  const double k1 = k1_from_thrust(5.32, 23754.0);
  EXPECT_NEAR(k1 * std::pow(23754.0 / 60.0, 2), 5.32, 1e-12);
  EXPECT_NEAR(space_cobot().lambda_rpm * 23754.0 * 23754.0, 5.32, 1e-12);
}

TEST(Vehicle, RotorGeometryIsUnitAndAtArmLength) {
  for (const Rotor& r : space_cobot().rotors) {
    EXPECT_NEAR(r.axis.norm(), 1.0, 1e-15);
    EXPECT_NEAR(r.position.norm(), 0.16, 1e-15);
    EXPECT_NEAR(r.position.z(), 0.0, 0.0);
  }
}

TEST(Vehicle, ActuationMatrixIsFullRankSoEveryWrenchIsReachable) {
  const Eigen::MatrixXd a = actuation_matrix(space_cobot());
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a);
  EXPECT_GT(svd.singularValues().minCoeff(), 1e-2);
}

TEST(Vehicle, ActuationEqualsSumOfRotorWrenches) {
  const VehicleDesign v = space_cobot();
  const Eigen::Vector3d offset(0.1, -0.2, 0.3);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::MatrixXd a = actuation_matrix(v, offset, rot);
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d u = rot * v.rotors[i].axis;
    const Eigen::Vector3d f = 0.37 * u;  // thrust of 0.37 N
    const Eigen::Vector3d m = (offset + rot * v.rotors[i].position).cross(f) - v.rotors[i].spin * v.k2_over_k1 * f;
    EXPECT_LT((a.col(i).head<3>() * 0.37 - f).norm(), 1e-15);
    EXPECT_LT((a.col(i).tail<3>() * 0.37 - m).norm(), 1e-15);
  }
}

TEST(Vehicle, ValidationNamesTheField) {
  VehicleDesign v = space_cobot();
  v.mass = 0.0;
  EXPECT_THROW(
      {
        try {
          v.validate("vehicles[0]");
        } catch (const core::ValidationError& e) {
          EXPECT_EQ(e.field(), "vehicles[0].mass");
          throw;
        }
      },
      core::ValidationError);
  v = space_cobot();
  v.rotors[2].axis = Eigen::Vector3d(0, 0, 2);
  try {
    v.validate("v");
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "v.rotors[2].axis");
  }
  v = space_cobot();
  v.rotors[4].spin = 0;
  try {
    v.validate("v");
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "v.rotors[4].spin");
  }
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
