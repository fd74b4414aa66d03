#pragma once
// Tracking errors by state group (the thesis's eqs. 6.8-6.11 for any model): for
// every group of the model, ||x_g - r_g|| for a vector group, ||Delta Theta||
// (eq. 5.32) for a unit quaternion, |wrap(x - r)| for an angle.  Each group has a
// label: its name, except the orientation group (the first quaternion group, else
// the first angle group), which is "att" -- so the free-flyer's labels are
// p, v, att, w and those of a family with a yaw angle p, att, v, yaw_rate.  Steps files and
// summaries name their columns by these labels.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/model.hpp"

namespace ocplab::control {

class TrackingErrors {
 public:
  TrackingErrors() = default;
  explicit TrackingErrors(const core::Model& model);

  [[nodiscard]] const std::vector<std::string>& labels() const { return labels_; }
  [[nodiscard]] int size() const { return static_cast<int>(groups_.size()); }
  /// The index of a label, -1 if the model has no such group.
  [[nodiscard]] int index(const std::string& label) const;
  [[nodiscard]] const core::StateGroup& group(int i) const { return groups_[static_cast<std::size_t>(i)]; }
  /// out[i] = the error of group i between x and ref (both nx).  Does not allocate.
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& ref,
                Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  std::vector<core::StateGroup> groups_;
  std::vector<std::string> labels_;
};

/// The label of the orientation group.
inline constexpr const char* kAttitudeLabel = "att";

/// The position of a state: group "p" zero-padded to 3-D (zero without one), for
/// clearances and the online planner's deviation trigger.
Eigen::Vector3d position_of(const core::Model& model, const Eigen::VectorXd& x);

}  // namespace ocplab::control
