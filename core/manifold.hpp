#pragma once
// The state manifold: vectors with unit-quaternion slices.  x (+) dx moves along
// the manifold (quaternion slices by q (x) exp(dq), others additively), so
// dx has ndx = nx - (number of quaternions) components.
#include <Eigen/Core>
#include <span>
#include <vector>

namespace ocplab::core {

class Model;

/// The tangent-space maps, block-aware and allocation-free: a state is a list of
/// vector segments and unit-quaternion segments (4 values, 3 tangent
/// directions).  E(x) = d(x (+) dx)/d(dx) is the identity on vector segments and
/// 1/2 Q(q) [0; I] on quaternions; its pseudo-inverse E^+ = 4 E^T on quaternions.
/// The free functions below are allocating conveniences over it; the QP of a
/// real-time iteration lives in these coordinates.
class TangentSpace {
 public:
  /// A state of nx components with unit quaternions starting at quaternion_offsets.
  TangentSpace(int nx, std::span<const int> quaternion_offsets);
  explicit TangentSpace(const Model& model);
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



/// x (+) dx.
Eigen::VectorXd state_plus(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& dx,
                           std::span<const int> quaternion_offsets);
/// x1 (-) x2, such that x2 (+) (x1 (-) x2) = x1.
Eigen::VectorXd state_minus(const Eigen::Ref<const Eigen::VectorXd>& x1, const Eigen::Ref<const Eigen::VectorXd>& x2,
                            std::span<const int> quaternion_offsets);
/// E(x) = d(x (+) dx)/d(dx) at dx = 0 (nx x ndx); a quaternion block is 0.5 q (x) [0, I].
Eigen::MatrixXd tangent_basis(const Eigen::Ref<const Eigen::VectorXd>& x, std::span<const int> quaternion_offsets);
/// Renormalizes every quaternion slice in place.
void normalize_quaternions(Eigen::Ref<Eigen::VectorXd> x, std::span<const int> quaternion_offsets);

}  // namespace ocplab::core
