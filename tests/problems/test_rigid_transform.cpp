#include "problems/freeflyer/rigid_transform.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "integrators/rk4.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"

namespace ocplab::problems::freeflyer {
namespace {

TEST(RigidTransform, PointVelocityIsTheDerivativeOfPointPosition) {
  // Fly the single model, track a body point by eq. 4.36 and differentiate it
  // numerically: it must equal eq. 4.37's velocity.
  const RigidAssembly a = single_configuration();
  const FreeFlyerModel model = FreeFlyerModel::for_assembly(a);
  const std::vector<double> p = model.parameters(a);
  integrators::Rk4 rk4(model, {.substeps = 4});
  Eigen::Matrix<double, 13, 1> x;
  x << 0.1, 0.2, 0.3, 0.5, -0.2, 0.1, 1, 0, 0, 0, 0.4, -0.3, 0.8;
  const Eigen::Vector3d offset(0.0, 0.4, -0.1);
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(6, 0.2);
  const double h = 1e-4;
  Eigen::VectorXd xp(13), xm(13);
  rk4.step(x, u, p, h, xp);
  rk4.step(x, u, p, -h, xm);  // RK4 integrates backwards with a negative step
  const Eigen::Matrix<double, 13, 1> a_state = transform_state_to_point(x, offset);
  const Eigen::Vector3d pos_p = transform_state_to_point(xp, offset).head<3>();
  const Eigen::Vector3d pos_m = transform_state_to_point(xm, offset).head<3>();
  EXPECT_LT(((pos_p - pos_m) / (2 * h) - a_state.segment<3>(3)).norm(), 1e-7);
}

TEST(RigidTransform, OffsetAndItsNegativeAreInverse) {
  Eigen::Matrix<double, 13, 1> x;
  const Eigen::Quaterniond q = Eigen::Quaterniond(Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -1, 2).normalized()));
  x << 1, 2, 3, 0.1, 0.2, 0.3, q.w(), q.x(), q.y(), q.z(), 0.3, -0.6, 0.2;
  const Eigen::Vector3d r(0.0, -0.4, 0.066);
  const auto back = transform_state_to_point(transform_state_to_point(x, r), -r);
  EXPECT_LT((back - x).norm(), 1e-14);
}

TEST(RigidTransform, AccelerationMatchesCentripetalClosedForm) {
  // Pure spin about z at rate w: a point at radius r sees w^2 r towards the axis.
  const Eigen::Vector3d a = transform_acceleration_to_point(Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
                                                           Eigen::Vector3d(0, 0, 2.0), Eigen::Vector3d::Zero(),
                                                           Eigen::Vector3d(0.5, 0, 0));
  EXPECT_LT((a - Eigen::Vector3d(-2.0, 0, 0)).norm(), 1e-15);
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
