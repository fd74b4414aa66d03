#include "control/tracking.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/attitude_error.hpp"

namespace ocplab::control {

TrackingErrors::TrackingErrors(const core::Model& model) : groups_(model.state_groups()) {
  int orientation = -1;
  for (std::size_t i = 0; i < groups_.size() && orientation < 0; ++i) {
    if (groups_[i].kind == core::GroupKind::quaternion) orientation = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < groups_.size() && orientation < 0; ++i) {
    if (groups_[i].kind == core::GroupKind::angle) orientation = static_cast<int>(i);
  }
  for (std::size_t i = 0; i < groups_.size(); ++i) {
    labels_.push_back(static_cast<int>(i) == orientation ? kAttitudeLabel : groups_[i].name);
  }
}

int TrackingErrors::index(const std::string& label) const {
  const auto it = std::find(labels_.begin(), labels_.end(), label);
  return it == labels_.end() ? -1 : static_cast<int>(it - labels_.begin());
}

void TrackingErrors::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& ref,
                              Eigen::Ref<Eigen::VectorXd> out) const {
  for (std::size_t i = 0; i < groups_.size(); ++i) {
    const core::StateGroup& g = groups_[i];
    const auto k = static_cast<Eigen::Index>(i);
    switch (g.kind) {
      case core::GroupKind::quaternion: {
        const core::Quat<double> q{x[g.offset], x[g.offset + 1], x[g.offset + 2], x[g.offset + 3]};
        const core::Quat<double> qr{ref[g.offset], ref[g.offset + 1], ref[g.offset + 2], ref[g.offset + 3]};
        const core::Vec3<double> d = core::attitude_error_dtheta(q, qr);
        out[k] = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        break;
      }
      case core::GroupKind::angle:
        out[k] = std::abs(std::remainder(x[g.offset] - ref[g.offset], 2.0 * std::numbers::pi));
        break;
      case core::GroupKind::vector: out[k] = (x.segment(g.offset, g.size) - ref.segment(g.offset, g.size)).norm(); break;
    }
  }
}

Eigen::Vector3d position_of(const core::Model& model, const Eigen::VectorXd& x) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (const core::StateGroup& g : model.state_groups()) {
    if (g.name != "p" || g.kind != core::GroupKind::vector) continue;
    // (by coefficient: a dynamic head() of a 3-vector trips GCC 12's -Warray-bounds under AVX)
    for (int i = 0; i < std::min(3, g.size); ++i) p[i] = x[g.offset + i];
  }
  return p;
}

}  // namespace ocplab::control
