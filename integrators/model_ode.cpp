#include "integrators/model_ode.hpp"

#include "core/validation.hpp"

namespace ocplab::integrators {

ModelOdeSystem::ModelOdeSystem(const core::Model& model, std::span<const double> u, std::span<const double> p)
    : model_(model), u_(model.nu()), p_(p.begin(), p.end()), xdot_(model.nx()), fu_(model.nx(), model.nu()) {
  model_.validate_parameters(p_);
  set_input(u);
}

void ModelOdeSystem::set_input(std::span<const double> u) {
  if (static_cast<int>(u.size()) != model_.nu()) {
    throw core::ValidationError("u", "expected " + std::to_string(model_.nu()) + " inputs, got " +
                                         std::to_string(u.size()));
  }
  for (int i = 0; i < model_.nu(); ++i) {
    core::require_finite("u[" + std::to_string(i) + "]", u[i]);
    u_[i] = u[i];
  }
}

bool ModelOdeSystem::rhs(double /*t*/, std::span<const double> x, std::span<double> xdot) const {
  model_.compute(x, std::span<const double>(u_.data(), static_cast<std::size_t>(u_.size())), p_, xdot);
  return true;
}

bool ModelOdeSystem::jacobian(double /*t*/, std::span<const double> x, Eigen::Ref<Eigen::MatrixXd> j) const {
  const Eigen::Map<const Eigen::VectorXd> xv(x.data(), static_cast<Eigen::Index>(x.size()));
  model_.jacobian(xv, u_, p_, xdot_, j, fu_);
  return true;
}

}  // namespace ocplab::integrators
