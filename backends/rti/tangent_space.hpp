#pragma once
// The state manifold's tangent-space maps, block-aware and allocation-free:
// a state is a list of vector segments and unit-quaternion segments (4 values,
// 3 tangent directions).  E(x) = d(x (+) dx)/d(dx) is the identity on vector
// segments and 1/2 Q(q) [0; I] on quaternions; its pseudo-inverse E^+ = 4 E^T
// on quaternions.  The QP of a real-time iteration lives in these coordinates.
#include <Eigen/Core>
#include <vector>

#include "core/model.hpp"

namespace ocplab::backends::rti {

class TangentSpace {
 public:
  explicit TangentSpace(const core::Model& model);
  [[nodiscard]] int nx() const { return nx_; }
  [[nodiscard]] int ndx() const { return ndx_; }
  /// Tangent index of vector component i, or -1 for quaternion components.
  [[nodiscard]] int tangent_index(int i) const { return tangent_index_[static_cast<std::size_t>(i)]; }
  [[nodiscard]] bool is_quaternion_component(int i) const { return tangent_index(i) < 0; }

  /// out = x (+) dx (out may alias x).
  void plus(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& dx,
            Eigen::Ref<Eigen::VectorXd> out) const;
  /// out = x1 (-) x2 (ndx).
  void minus(const Eigen::Ref<const Eigen::VectorXd>& x1, const Eigen::Ref<const Eigen::VectorXd>& x2,
             Eigen::Ref<Eigen::VectorXd> out) const;
  /// out (rows x ndx) = m (rows x nx) E(x).
  void right_basis(const Eigen::Ref<const Eigen::MatrixXd>& m, const Eigen::Ref<const Eigen::VectorXd>& x,
                   Eigen::Ref<Eigen::MatrixXd> out) const;
  /// out (ndx x cols) = E(x)^T m (nx x cols).
  void left_basis_transpose(const Eigen::Ref<const Eigen::MatrixXd>& m, const Eigen::Ref<const Eigen::VectorXd>& x,
                            Eigen::Ref<Eigen::MatrixXd> out) const;
  /// out (ndx x cols) = E(x)^+ m (nx x cols).
  void left_pseudo_inverse(const Eigen::Ref<const Eigen::MatrixXd>& m, const Eigen::Ref<const Eigen::VectorXd>& x,
                           Eigen::Ref<Eigen::MatrixXd> out) const;

 private:
  struct Segment {
    int x = 0, dx = 0, size = 0;  // offsets and size in x (4 for quaternions)
    bool quaternion = false;
  };
  std::vector<Segment> segments_;
  std::vector<int> tangent_index_;
  int nx_ = 0, ndx_ = 0;
};

}  // namespace ocplab::backends::rti
