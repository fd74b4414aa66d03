#include "core/function.hpp"

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/ad_chunk.hpp"

namespace ocplab::core {

void VectorFunction::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                              std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out) const {
  compute(std::span<const double>(x.data(), static_cast<std::size_t>(x.size())),
          std::span<const double>(u.data(), static_cast<std::size_t>(u.size())), data,
          std::span<double>(out.data(), static_cast<std::size_t>(out.size())));
}

void VectorFunction::jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                              std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out,
                              Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju) const {
  if (!analytic_jacobian(x, u, data, out, jx, ju)) ad_jacobian(x, u, data, out, jx, ju);
}

void VectorFunction::ad_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                                 std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out,
                                 Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju) const {
  const int n_x = nx();
  const int n_u = nu();
  const int n_out = size();
  if (n_x > kMaxDimension || n_u > kMaxDimension || n_out > kMaxDimension) {
    throw std::length_error("VectorFunction::jacobian: nx, nu and size are limited to " +
                            std::to_string(kMaxDimension));
  }
  for_each_ad_chunk(n_x + n_u, [&]<class D>(int first, int count) {
    std::array<D, kMaxDimension> xd;
    std::array<D, kMaxDimension> ud;
    std::array<D, kMaxDimension> fd;
    const std::span<D> xs(xd.data(), n_x);
    const std::span<D> us(ud.data(), n_u);
    const std::span<D> fs(fd.data(), n_out);
    seed_chunk<D>(x, u, first, count, xs, us);
    compute(std::span<const D>(xs), std::span<const D>(us), data, fs);
    harvest_chunk<D>(fs, first, count, out, jx, ju);
  });
}

void VectorFunction::hessian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                             std::span<const double> data, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                             Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> jx,
                             Eigen::Ref<Eigen::MatrixXd> ju, Eigen::Ref<Eigen::MatrixXd> h) const {
  const int n_x = nx();
  const int n_u = nu();
  if (n_x + n_u > kMaxHessianInputs) {
    throw std::length_error("VectorFunction::hessian: nx + nu is limited to " + std::to_string(kMaxHessianInputs));
  }
  with_second_order_dual(n_x + n_u, [&]<class D2>() {
    std::vector<D2> xd(static_cast<std::size_t>(n_x)), ud(static_cast<std::size_t>(n_u)),
        fd(static_cast<std::size_t>(size()));
    seed_second_order<D2>(x, u, std::span<D2>(xd), std::span<D2>(ud));
    compute(std::span<const D2>(xd), std::span<const D2>(ud), data, std::span<D2>(fd));
    harvest_second_order<D2>(std::span<const D2>(fd), lambda, out, jx, ju, h);
  });
}

}  // namespace ocplab::core
