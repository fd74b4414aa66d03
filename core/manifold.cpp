#include "core/manifold.hpp"

#include <algorithm>

#include "core/model.hpp"
#include "core/quaternion.hpp"

namespace ocplab::core {
namespace {

/// The 4 x 3 block 1/2 Q(q) [0; I] of E at quaternion q = [w, x, y, z].
Eigen::Matrix<double, 4, 3> quaternion_basis(const Eigen::Ref<const Eigen::VectorXd>& x, int at) {
  const double w = x[at], a = x[at + 1], b = x[at + 2], c = x[at + 3];
  Eigen::Matrix<double, 4, 3> e;
  // 0.5 q (x) [0, e_k] for k = 0, 1, 2.
  e << -a, -b, -c,  //
      w, -c, b,     //
      c, w, -a,     //
      -b, a, w;
  return 0.5 * e;
}

}  // namespace

TangentSpace::TangentSpace(const Model& model) : TangentSpace(model.nx(), model.quaternion_offsets()) {}

TangentSpace::TangentSpace(int nx, std::span<const int> q) : nx_(nx) {
  tangent_index_.assign(static_cast<std::size_t>(nx_), -1);
  int i = 0, j = 0;
  while (i < nx_) {
    const bool is_q = std::find(q.begin(), q.end(), i) != q.end();
    if (is_q) {
      segments_.push_back({i, j, 4, true});
      i += 4;
      j += 3;
      continue;
    }
    // Extend the current vector segment or start one.
    if (!segments_.empty() && !segments_.back().quaternion && segments_.back().x + segments_.back().size == i) {
      ++segments_.back().size;
    } else {
      segments_.push_back({i, j, 1, false});
    }
    tangent_index_[static_cast<std::size_t>(i)] = j;
    ++i;
    ++j;
  }
  ndx_ = j;
}

void TangentSpace::plus(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& dx,
                        Eigen::Ref<Eigen::VectorXd> out) const {
  for (const Segment& s : segments_) {
    if (s.quaternion) {
      const Quat<double> q = quat_plus(Quat<double>{x[s.x], x[s.x + 1], x[s.x + 2], x[s.x + 3]},
                                                   Vec3<double>{dx[s.dx], dx[s.dx + 1], dx[s.dx + 2]});
      for (int k = 0; k < 4; ++k) out[s.x + k] = q[k];
    } else {
      out.segment(s.x, s.size) = x.segment(s.x, s.size) + dx.segment(s.dx, s.size);
    }
  }
}

void TangentSpace::minus(const Eigen::Ref<const Eigen::VectorXd>& x1, const Eigen::Ref<const Eigen::VectorXd>& x2,
                         Eigen::Ref<Eigen::VectorXd> out) const {
  for (const Segment& s : segments_) {
    if (s.quaternion) {
      const Vec3<double> d = quat_minus(Quat<double>{x1[s.x], x1[s.x + 1], x1[s.x + 2], x1[s.x + 3]},
                                                    Quat<double>{x2[s.x], x2[s.x + 1], x2[s.x + 2], x2[s.x + 3]});
      for (int k = 0; k < 3; ++k) out[s.dx + k] = d[k];
    } else {
      out.segment(s.dx, s.size) = x1.segment(s.x, s.size) - x2.segment(s.x, s.size);
    }
  }
}

void TangentSpace::right_basis(const Eigen::Ref<const Eigen::MatrixXd>& m, const Eigen::Ref<const Eigen::VectorXd>& x,
                               Eigen::Ref<Eigen::MatrixXd> out) const {
  for (const Segment& s : segments_) {
    if (s.quaternion) {
      out.middleCols<3>(s.dx).noalias() = m.middleCols<4>(s.x) * quaternion_basis(x, s.x);
    } else {
      out.middleCols(s.dx, s.size) = m.middleCols(s.x, s.size);
    }
  }
}

void TangentSpace::left_basis_transpose(const Eigen::Ref<const Eigen::MatrixXd>& m,
                                        const Eigen::Ref<const Eigen::VectorXd>& x,
                                        Eigen::Ref<Eigen::MatrixXd> out) const {
  for (const Segment& s : segments_) {
    if (s.quaternion) {
      out.middleRows<3>(s.dx).noalias() = quaternion_basis(x, s.x).transpose() * m.middleRows<4>(s.x);
    } else {
      out.middleRows(s.dx, s.size) = m.middleRows(s.x, s.size);
    }
  }
}

void TangentSpace::left_pseudo_inverse(const Eigen::Ref<const Eigen::MatrixXd>& m,
                                       const Eigen::Ref<const Eigen::VectorXd>& x,
                                       Eigen::Ref<Eigen::MatrixXd> out) const {
  for (const Segment& s : segments_) {
    if (s.quaternion) {
      out.middleRows<3>(s.dx).noalias() = 4.0 * quaternion_basis(x, s.x).transpose() * m.middleRows<4>(s.x);
    } else {
      out.middleRows(s.dx, s.size) = m.middleRows(s.x, s.size);
    }
  }
}

Eigen::VectorXd state_plus(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& dx,
                           std::span<const int> quaternion_offsets) {
  Eigen::VectorXd out(x.size());
  TangentSpace(static_cast<int>(x.size()), quaternion_offsets).plus(x, dx, out);
  return out;
}

Eigen::VectorXd state_minus(const Eigen::Ref<const Eigen::VectorXd>& x1, const Eigen::Ref<const Eigen::VectorXd>& x2,
                            std::span<const int> quaternion_offsets) {
  const TangentSpace t(static_cast<int>(x1.size()), quaternion_offsets);
  Eigen::VectorXd out(t.ndx());
  t.minus(x1, x2, out);
  return out;
}

Eigen::MatrixXd tangent_basis(const Eigen::Ref<const Eigen::VectorXd>& x, std::span<const int> quaternion_offsets) {
  const TangentSpace t(static_cast<int>(x.size()), quaternion_offsets);
  Eigen::MatrixXd e(x.size(), t.ndx());
  t.right_basis(Eigen::MatrixXd::Identity(x.size(), x.size()), x, e);
  return e;
}

void normalize_quaternions(Eigen::Ref<Eigen::VectorXd> x, std::span<const int> quaternion_offsets) {
  for (int i : quaternion_offsets) x.segment<4>(i).normalize();
}

}  // namespace ocplab::core
