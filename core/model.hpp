#pragma once
// The Model abstraction: continuous dynamics xdot = f(x, u; p), a VectorFunction
// whose data are the model parameters p (plain doubles, never differentiated,
// passed with every call: a configuration switch such as grasping a payload
// changes p, not the model object).
//
// A concrete model derives from ModelBase<Concrete> and writes
//   template <class T> void eval(std::span<const T> x, std::span<const T> u,
//                                std::span<const double> p, std::span<T> xdot) const;
// Backends and integrators only ever see `const Model&`.
#include <span>
#include <string>
#include <vector>

#include "core/function.hpp"

namespace ocplab::core {

enum class GroupKind {
  vector,      // Euclidean components
  quaternion,  // a unit quaternion [w, x, y, z] (4 components, 3 tangent directions)
  angle,       // a scalar angle in rad (differences wrap to (-pi, pi])
};

/// A named slice of the state (a position, an attitude, ...); costs, bounds and
/// obstacles refer to state components by these names, so they work for every model.
struct StateGroup {
  std::string name;
  int offset = 0;
  int size = 0;
  GroupKind kind = GroupKind::vector;
};

class Model : public VectorFunction {
 public:
  [[nodiscard]] virtual std::string name() const = 0;
  [[nodiscard]] virtual int np() const = 0;
  [[nodiscard]] int size() const final { return nx(); }
  /// The state's named slices (default: one vector group "x").  Must cover
  /// disjoint ranges; components outside every group are allowed.
  [[nodiscard]] virtual std::vector<StateGroup> state_groups() const;
  [[nodiscard]] virtual std::vector<std::string> state_names() const;
  [[nodiscard]] virtual std::vector<std::string> input_names() const;
  /// Throws ValidationError naming the offending entry if p is unusable.
  virtual void validate_parameters(std::span<const double> p) const;

  /// A hand-derived Jacobian, as an optimization of the AD one (VectorFunction::
  /// jacobian): a model that overrides it must have a test proving the two equal.
  /// Returns false when the model has none (the default).  Must not allocate.
  virtual bool analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& /*x*/,
                                 const Eigen::Ref<const Eigen::VectorXd>& /*u*/, std::span<const double> /*p*/,
                                 Eigen::Ref<Eigen::VectorXd> /*xdot*/, Eigen::Ref<Eigen::MatrixXd> /*fx*/,
                                 Eigen::Ref<Eigen::MatrixXd> /*fu*/) const {
    return false;
  }
  [[nodiscard]] virtual bool has_analytic_jacobian() const { return false; }
  /// Structure of analytic_jacobian's fx: for every state row, the state columns
  /// that may be nonzero for some x, u, p (a superset is fine; a test must prove
  /// it covers every nonzero).  Empty (the default): dense.
  [[nodiscard]] virtual std::vector<std::vector<int>> analytic_jacobian_pattern() const { return {}; }

  /// Start index of every unit-quaternion slice (from state_groups()).
  [[nodiscard]] std::vector<int> quaternion_offsets() const;
  /// Dimension of the tangent space of the state (nx minus one per quaternion).
  [[nodiscard]] int ndx() const { return nx() - static_cast<int>(quaternion_offsets().size()); }
  /// The group of that name; throws ValidationError("state group", ...) if absent.
  [[nodiscard]] StateGroup group(const std::string& name) const;
};

template <class Derived>
class ModelBase : public FunctionBase<Derived, Model> {};

}  // namespace ocplab::core
