#pragma once
// Seeding and harvesting of one forward-mode AD chunk over the joint input
// z = [x; u]: directions first .. first + count - 1 of z are seeded in the duals.
#include <Eigen/Core>
#include <span>

namespace ocplab::core {

/// xd[i] = x[i] with derivative e_(i - first) when i is in the chunk; likewise
/// ud[i] for direction nx + i.
template <class D>
void seed_chunk(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u, int first,
                int count, std::span<D> xd, std::span<D> ud) {
  const int nx = static_cast<int>(x.size());
  for (int i = 0; i < nx; ++i) {
    xd[i] = D(x[i]);
    if (i >= first && i < first + count) xd[i].d[i - first] = 1.0;
  }
  for (int i = 0; i < static_cast<int>(u.size()); ++i) {
    ud[i] = D(u[i]);
    const int dir = nx + i;
    if (dir >= first && dir < first + count) ud[i].d[dir - first] = 1.0;
  }
}

/// Writes values of yd into y and their chunk derivatives into the columns
/// first .. first + count - 1 of [jx ju] (jx has nx columns).
template <class D>
void harvest_chunk(std::span<const D> yd, int first, int count, Eigen::Ref<Eigen::VectorXd> y,
                   Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju) {
  const int nx = static_cast<int>(jx.cols());
  for (int r = 0; r < static_cast<int>(yd.size()); ++r) {
    y[r] = yd[r].v;
    for (int k = 0; k < count; ++k) {
      const int dir = first + k;
      if (dir < nx) {
        jx(r, dir) = yd[r].d[k];
      } else {
        ju(r, dir - nx) = yd[r].d[k];
      }
    }
  }
}

}  // namespace ocplab::core
