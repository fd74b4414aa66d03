#pragma once
// A core::Model with a held input u and parameters p as an OdeSystem for CVODE,
// with the AD Jacobian df/dx.
#include <vector>

#include "core/model.hpp"
#include "integrators/cvode.hpp"

namespace ocplab::integrators {

class ModelOdeSystem : public OdeSystem {
 public:
  /// The model must outlive this object; u and p are copied.
  ModelOdeSystem(const core::Model& model, std::span<const double> u, std::span<const double> p);

  /// Changes the held input (call Cvode::reset afterwards: the RHS jumps).
  void set_input(std::span<const double> u);

  int size() const override { return model_.nx(); }
  bool rhs(double t, std::span<const double> x, std::span<double> xdot) const override;
  bool jacobian(double t, std::span<const double> x, Eigen::Ref<Eigen::MatrixXd> j) const override;

 private:
  const core::Model& model_;
  Eigen::VectorXd u_;
  std::vector<double> p_;
  mutable Eigen::VectorXd xdot_;
  mutable Eigen::MatrixXd fu_;
};

}  // namespace ocplab::integrators
