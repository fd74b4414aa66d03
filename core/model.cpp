#include "core/model.hpp"

#include <array>
#include <cmath>
#include <stdexcept>

#include "core/ad_chunk.hpp"
#include "core/validation.hpp"

namespace ocplab::core {

std::vector<std::string> Model::state_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < nx(); ++i) names.push_back("x" + std::to_string(i));
  return names;
}

std::vector<std::string> Model::input_names() const {
  std::vector<std::string> names;
  for (int i = 0; i < nu(); ++i) names.push_back("u" + std::to_string(i));
  return names;
}

void Model::validate_parameters(std::span<const double> p) const {
  if (static_cast<int>(p.size()) != np()) {
    throw ValidationError("parameters", "expected " + std::to_string(np()) + " values for model " + name() +
                                            ", got " + std::to_string(p.size()));
  }
  for (std::size_t i = 0; i < p.size(); ++i) require_finite("parameters[" + std::to_string(i) + "]", p[i]);
}

void Model::evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                     std::span<const double> p, Eigen::Ref<Eigen::VectorXd> xdot) const {
  dynamics(std::span<const double>(x.data(), static_cast<std::size_t>(x.size())),
           std::span<const double>(u.data(), static_cast<std::size_t>(u.size())), p,
           std::span<double>(xdot.data(), static_cast<std::size_t>(xdot.size())));
}

void Model::jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                     std::span<const double> p, Eigen::Ref<Eigen::VectorXd> xdot, Eigen::Ref<Eigen::MatrixXd> fx,
                     Eigen::Ref<Eigen::MatrixXd> fu) const {
  const int n_x = nx();
  const int n_u = nu();
  if (n_x > kMaxDimension || n_u > kMaxDimension) {
    throw std::length_error("Model::jacobian: nx and nu are limited to " + std::to_string(kMaxDimension));
  }
  for_each_ad_chunk(n_x + n_u, [&]<class D>(int first, int count) {
    std::array<D, kMaxDimension> xd;
    std::array<D, kMaxDimension> ud;
    std::array<D, kMaxDimension> fd;
    const std::span<D> xs(xd.data(), n_x);
    const std::span<D> us(ud.data(), n_u);
    const std::span<D> fs(fd.data(), n_x);
    seed_chunk<D>(x, u, first, count, xs, us);
    dynamics(std::span<const D>(xs), std::span<const D>(us), p, fs);
    harvest_chunk<D>(fs, first, count, xdot, fx, fu);
  });
}

}  // namespace ocplab::core
