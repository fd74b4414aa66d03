#pragma once
// The Model abstraction: continuous dynamics xdot = f(x, u; p), written once as a
// template over the scalar type and differentiated by forward-mode AD.
//
// A concrete model is a class with
//   int nx() const; int nu() const; int np() const;
//   template <class T> void eval(std::span<const T> x, std::span<const T> u,
//                                std::span<const double> p, std::span<T> xdot) const;
// and derives from ModelBase<Concrete>, which instantiates `eval` for every
// scalar type in ModelScalars and exposes it through the virtual Model interface.
// Backends and integrators only ever see `const Model&`: a new model plugs in
// without touching them.  Parameters p are plain doubles (never differentiated)
// and are passed with every call, so a configuration switch (e.g. grasping a
// payload) changes p, not the model object.
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "core/dual.hpp"

namespace ocplab::core {

// Scalar types every model is instantiated with.  The dual sizes are the AD
// chunk widths: a Jacobian with n = nx + nu columns uses the smallest chunk that
// fits, and chunks of the largest for n > 40.
using Dual20 = ad::Dual<double, 20>;
using Dual28 = ad::Dual<double, 28>;
using Dual40 = ad::Dual<double, 40>;

template <class... S>
struct ScalarList {};
using ModelScalars = ScalarList<double, Dual20, Dual28, Dual40>;

/// The dynamics entry point for one scalar type.
template <class S>
class DynamicsFor {
 public:
  virtual void dynamics(std::span<const S> x, std::span<const S> u, std::span<const double> p,
                        std::span<S> xdot) const = 0;

 protected:
  ~DynamicsFor() = default;
};

template <class List>
class DynamicsInterface;
template <class... S>
class DynamicsInterface<ScalarList<S...>> : public DynamicsFor<S>... {
 public:
  using DynamicsFor<S>::dynamics...;

 protected:
  ~DynamicsInterface() = default;
};

/// Type-erased model seen by integrators, transcriptions and backends.
class Model : public DynamicsInterface<ModelScalars> {
 public:
  virtual ~Model() = default;

  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual int nx() const = 0;
  [[nodiscard]] virtual int nu() const = 0;
  [[nodiscard]] virtual int np() const = 0;
  /// Start index of every unit-quaternion slice [w, x, y, z] of the state.
  [[nodiscard]] virtual std::vector<int> quaternion_offsets() const { return {}; }
  [[nodiscard]] virtual std::vector<std::string> state_names() const;
  [[nodiscard]] virtual std::vector<std::string> input_names() const;
  /// Throws ValidationError naming the offending entry if p is unusable.
  virtual void validate_parameters(std::span<const double> p) const;

  /// Dimension of the tangent space of the state (nx minus one per quaternion).
  [[nodiscard]] int ndx() const { return nx() - static_cast<int>(quaternion_offsets().size()); }

  /// xdot = f(x, u; p) in doubles.
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                std::span<const double> p, Eigen::Ref<Eigen::VectorXd> xdot) const;

  /// xdot and its Jacobians fx = df/dx (nx x nx) and fu = df/du (nx x nu), by
  /// forward-mode AD.  Allocates nothing: all duals live on the stack, so nx and
  /// nu are each limited to kMaxDimension.
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                std::span<const double> p, Eigen::Ref<Eigen::VectorXd> xdot, Eigen::Ref<Eigen::MatrixXd> fx,
                Eigen::Ref<Eigen::MatrixXd> fu) const;

  static constexpr int kMaxDimension = 64;
};

/// CRTP bridge from a concrete model's template `eval` to every virtual entry.
template <class Derived, class Base, class List>
class DynamicsBridge;
template <class Derived, class Base>
class DynamicsBridge<Derived, Base, ScalarList<>> : public Base {};
template <class Derived, class Base, class S, class... Rest>
class DynamicsBridge<Derived, Base, ScalarList<S, Rest...>>
    : public DynamicsBridge<Derived, Base, ScalarList<Rest...>> {
 public:
  using Model::dynamics;
  void dynamics(std::span<const S> x, std::span<const S> u, std::span<const double> p,
                std::span<S> xdot) const final {
    static_cast<const Derived&>(*this).template eval<S>(x, u, p, xdot);
  }
};

template <class Derived>
class ModelBase : public DynamicsBridge<Derived, Model, ModelScalars> {};

/// Runs `body.template operator()<D>(first, count)` for consecutive chunks of
/// at most D::kDirections of n directions, choosing the chunk type D from the
/// ModelScalars duals.  Used by every AD driver (model Jacobians, RK4
/// sensitivities) so that the chunking policy lives in one place.
template <class Body>
void for_each_ad_chunk(int n, Body&& body) {
  if (n <= Dual20::kDirections) {
    body.template operator()<Dual20>(0, n);
  } else if (n <= Dual28::kDirections) {
    body.template operator()<Dual28>(0, n);
  } else {
    for (int first = 0; first < n; first += Dual40::kDirections) {
      body.template operator()<Dual40>(first, std::min(Dual40::kDirections, n - first));
    }
  }
}

}  // namespace ocplab::core
