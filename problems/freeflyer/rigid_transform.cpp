#include "problems/freeflyer/rigid_transform.hpp"

#include <Eigen/Geometry>

namespace ocplab::problems::freeflyer {

Eigen::Matrix<double, 13, 1> transform_state_to_point(const Eigen::Matrix<double, 13, 1>& x,
                                                      const Eigen::Vector3d& offset) {
  const Eigen::Quaterniond q(x[6], x[7], x[8], x[9]);
  const Eigen::Matrix3d r = q.normalized().toRotationMatrix();
  const Eigen::Vector3d w = x.segment<3>(10);
  Eigen::Matrix<double, 13, 1> out = x;
  out.segment<3>(0) = x.segment<3>(0) + r * offset;
  out.segment<3>(3) = x.segment<3>(3) + r * w.cross(offset);
  return out;
}

Eigen::Vector3d transform_acceleration_to_point(const Eigen::Vector3d& a_b, const Eigen::Matrix3d& r_q,
                                                const Eigen::Vector3d& w_body, const Eigen::Vector3d& alpha_body,
                                                const Eigen::Vector3d& offset) {
  return a_b + r_q * (alpha_body.cross(offset) + w_body.cross(w_body.cross(offset)));
}

}  // namespace ocplab::problems::freeflyer
