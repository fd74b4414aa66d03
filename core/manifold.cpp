#include "core/manifold.hpp"

#include <algorithm>

#include "core/quaternion.hpp"

namespace ocplab::core {
namespace {

bool starts_quaternion(std::span<const int> offsets, int i) {
  return std::find(offsets.begin(), offsets.end(), i) != offsets.end();
}

Quat<double> quat_at(const Eigen::Ref<const Eigen::VectorXd>& x, int i) { return {x[i], x[i + 1], x[i + 2], x[i + 3]}; }

}  // namespace

Eigen::VectorXd state_plus(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& dx,
                           std::span<const int> quaternion_offsets) {
  Eigen::VectorXd out(x.size());
  int j = 0;
  for (int i = 0; i < x.size();) {
    if (starts_quaternion(quaternion_offsets, i)) {
      const Quat<double> q = quat_plus(quat_at(x, i), Vec3<double>{dx[j], dx[j + 1], dx[j + 2]});
      for (int k = 0; k < 4; ++k) out[i + k] = q[k];
      i += 4;
      j += 3;
    } else {
      out[i] = x[i] + dx[j];
      ++i;
      ++j;
    }
  }
  return out;
}

Eigen::VectorXd state_minus(const Eigen::Ref<const Eigen::VectorXd>& x1, const Eigen::Ref<const Eigen::VectorXd>& x2,
                            std::span<const int> quaternion_offsets) {
  Eigen::VectorXd out(x1.size() - static_cast<Eigen::Index>(quaternion_offsets.size()));
  int j = 0;
  for (int i = 0; i < x1.size();) {
    if (starts_quaternion(quaternion_offsets, i)) {
      const Vec3<double> d = quat_minus(quat_at(x1, i), quat_at(x2, i));
      for (int k = 0; k < 3; ++k) out[j + k] = d[k];
      i += 4;
      j += 3;
    } else {
      out[j++] = x1[i] - x2[i];
      ++i;
    }
  }
  return out;
}

Eigen::MatrixXd tangent_basis(const Eigen::Ref<const Eigen::VectorXd>& x, std::span<const int> quaternion_offsets) {
  const Eigen::Index ndx = x.size() - static_cast<Eigen::Index>(quaternion_offsets.size());
  Eigen::MatrixXd e = Eigen::MatrixXd::Zero(x.size(), ndx);
  int j = 0;
  for (int i = 0; i < x.size();) {
    if (starts_quaternion(quaternion_offsets, i)) {
      const Quat<double> q = quat_at(x, i);
      for (int k = 0; k < 3; ++k) {
        Vec3<double> w{0.0, 0.0, 0.0};
        w[k] = 1.0;
        const Quat<double> col = quat_kinematics(q, w);  // 0.5 q (x) [0, e_k]
        for (int r = 0; r < 4; ++r) e(i + r, j + k) = col[r];
      }
      i += 4;
      j += 3;
    } else {
      e(i, j) = 1.0;
      ++i;
      ++j;
    }
  }
  return e;
}

void normalize_quaternions(Eigen::Ref<Eigen::VectorXd> x, std::span<const int> quaternion_offsets) {
  for (int i : quaternion_offsets) x.segment<4>(i).normalize();
}

}  // namespace ocplab::core
