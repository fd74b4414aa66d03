#pragma once
// Vector functions out = f(x, u; data) written once as a template over the
// scalar type and differentiated by forward-mode AD.  Models (out = xdot, data =
// parameters), cost residuals and path constraints (data = the stage's
// references) all derive from VectorFunction, so every AD driver is written once.
//
// A concrete function is a class with
//   template <class T> void eval(std::span<const T> x, std::span<const T> u,
//                                std::span<const double> data, std::span<T> out) const;
// deriving from FunctionBase<Concrete, Interface> (Interface = VectorFunction or
// a subclass such as Model), which instantiates `eval` for every scalar type in
// FunctionScalars behind the virtual `compute` entry points.
#include <Eigen/Core>
#include <span>

#include "core/dual.hpp"

namespace ocplab::core {

// AD chunk widths: a Jacobian with n = nx + nu columns uses the smallest chunk
// that fits, and chunks of the largest for n > 40.
using Dual20 = ad::Dual<double, 20>;
using Dual28 = ad::Dual<double, 28>;
using Dual40 = ad::Dual<double, 40>;
// Forward-over-forward duals for exact second derivatives (n = nx + nu <= 28).
using Dual20x2 = ad::Dual<Dual20, 20>;
using Dual28x2 = ad::Dual<Dual28, 28>;

template <class... S>
struct ScalarList {};
using FunctionScalars = ScalarList<double, Dual20, Dual28, Dual40, Dual20x2, Dual28x2>;

/// The entry point for one scalar type.
template <class S>
class ComputeFor {
 public:
  virtual void compute(std::span<const S> x, std::span<const S> u, std::span<const double> data,
                       std::span<S> out) const = 0;

 protected:
  ~ComputeFor() = default;
};

template <class List>
class ComputeInterface;
template <class... S>
class ComputeInterface<ScalarList<S...>> : public ComputeFor<S>... {
 public:
  using ComputeFor<S>::compute...;

 protected:
  ~ComputeInterface() = default;
};

class VectorFunction : public ComputeInterface<FunctionScalars> {
 public:
  virtual ~VectorFunction() = default;
  [[nodiscard]] virtual int nx() const = 0;
  [[nodiscard]] virtual int nu() const = 0;
  [[nodiscard]] virtual int size() const = 0;  // dimension of out

  /// out = f(x, u; data) in doubles.
  void evaluate(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out) const;

  /// out and its Jacobians jx = d out/dx (size x nx), ju = d out/du (size x nu).
  /// Allocates nothing: all duals live on the stack, so nx, nu and size are each
  /// limited to kMaxDimension.
  /// Uses analytic_jacobian() when the function has one, else ad_jacobian().
  void jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> jx,
                Eigen::Ref<Eigen::MatrixXd> ju) const;
  /// The same by forward-mode AD, always (tests compare the two).
  void ad_jacobian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                   std::span<const double> data, Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> jx,
                   Eigen::Ref<Eigen::MatrixXd> ju) const;
  /// A hand-derived Jacobian as an optimization; false (the default) when there
  /// is none.  An override must not allocate and needs a test proving it equal to AD.
  virtual bool analytic_jacobian(const Eigen::Ref<const Eigen::VectorXd>& /*x*/,
                                 const Eigen::Ref<const Eigen::VectorXd>& /*u*/, std::span<const double> /*data*/,
                                 Eigen::Ref<Eigen::VectorXd> /*out*/, Eigen::Ref<Eigen::MatrixXd> /*jx*/,
                                 Eigen::Ref<Eigen::MatrixXd> /*ju*/) const {
    return false;
  }

  /// The Gauss-Newton blocks of the cost out^T diag(w) out, accumulated (out = f(x, u)):
  ///   hxx += 2 Jx^T W Jx, gx += 2 Jx^T W out, and with `with_input` also
  ///   hux += 2 Ju^T W Jx, huu += 2 Ju^T W Ju, gu += 2 Ju^T W out.
  /// A function with structure writes them directly, skipping the products of its
  /// Jacobians (the RTI's hot path); false (the default) when it does not, and the
  /// caller forms the products.  An override must not allocate and needs a test
  /// proving it equal to the products of jacobian().
  virtual bool accumulate_gauss_newton(const Eigen::Ref<const Eigen::VectorXd>& /*x*/,
                                       const Eigen::Ref<const Eigen::VectorXd>& /*u*/, std::span<const double> /*data*/,
                                       const Eigen::Ref<const Eigen::VectorXd>& /*w*/, bool /*with_input*/,
                                       Eigen::Ref<Eigen::VectorXd> /*out*/, Eigen::Ref<Eigen::MatrixXd> /*hxx*/,
                                       Eigen::Ref<Eigen::MatrixXd> /*hux*/, Eigen::Ref<Eigen::MatrixXd> /*huu*/,
                                       Eigen::Ref<Eigen::VectorXd> /*gx*/, Eigen::Ref<Eigen::VectorXd> /*gu*/) const {
    return false;
  }

  /// out, its Jacobians and the weighted Hessian h = sum_i lambda_i d2 out_i / dz2
  /// with z = [x; u] (n x n, n = nx + nu), by forward-over-forward AD.  Limited to
  /// n <= kMaxHessianInputs; allocates (it serves offline transcriptions).
  void hessian(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
               std::span<const double> data, const Eigen::Ref<const Eigen::VectorXd>& lambda,
               Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> jx, Eigen::Ref<Eigen::MatrixXd> ju,
               Eigen::Ref<Eigen::MatrixXd> h) const;

  static constexpr int kMaxDimension = 64;
  static constexpr int kMaxHessianInputs = 28;
};

/// Runs `body.template operator()<D2>()` with the nested dual type whose width
/// covers n <= 28 inputs (the second-order counterpart of for_each_ad_chunk).
template <class Body>
void with_second_order_dual(int n, Body&& body) {
  if (n <= Dual20::kDirections) {
    body.template operator()<Dual20x2>();
  } else {
    body.template operator()<Dual28x2>();
  }
}

/// Seeds z = [x; u] into nested duals: value direction j and outer direction j.
template <class D2>
void seed_second_order(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                       std::span<D2> xd, std::span<D2> ud) {
  using Inner = typename D2::Scalar;
  const int nx = static_cast<int>(x.size());
  auto seed = [](double value, int j) {
    D2 z(Inner(value, j));
    z.d[j] = Inner(1.0);
    return z;
  };
  for (int i = 0; i < nx; ++i) xd[i] = seed(x[i], i);
  for (int i = 0; i < static_cast<int>(u.size()); ++i) ud[i] = seed(u[i], nx + i);
}

/// Harvests values, the Jacobian [jx ju] and h += sum_i lambda_i Hessian(out_i).
template <class D2>
void harvest_second_order(std::span<const D2> out_d, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                          Eigen::Ref<Eigen::VectorXd> out, Eigen::Ref<Eigen::MatrixXd> jx,
                          Eigen::Ref<Eigen::MatrixXd> ju, Eigen::Ref<Eigen::MatrixXd> h) {
  const int nx = static_cast<int>(jx.cols());
  const int n = nx + static_cast<int>(ju.cols());
  h.setZero();
  for (int r = 0; r < static_cast<int>(out_d.size()); ++r) {
    out[r] = out_d[r].v.v;
    for (int j = 0; j < n; ++j) {
      const double dj = out_d[r].v.d[j];
      if (j < nx) {
        jx(r, j) = dj;
      } else {
        ju(r, j - nx) = dj;
      }
      if (lambda[r] != 0.0) {
        for (int k = 0; k < n; ++k) h(j, k) += lambda[r] * out_d[r].d[j].d[k];
      }
    }
  }
}

/// CRTP bridge from a concrete function's template `eval` to every `compute`.
template <class Derived, class Base, class List>
class FunctionBridge;
template <class Derived, class Base>
class FunctionBridge<Derived, Base, ScalarList<>> : public Base {};
template <class Derived, class Base, class S, class... Rest>
class FunctionBridge<Derived, Base, ScalarList<S, Rest...>> : public FunctionBridge<Derived, Base, ScalarList<Rest...>> {
 public:
  using VectorFunction::compute;
  void compute(std::span<const S> x, std::span<const S> u, std::span<const double> data,
               std::span<S> out) const final {
    static_cast<const Derived&>(*this).template eval<S>(x, u, data, out);
  }
};

template <class Derived, class Interface = VectorFunction>
class FunctionBase : public FunctionBridge<Derived, Interface, FunctionScalars> {};

/// Runs `body.template operator()<D>(first, count)` for consecutive chunks of at
/// most D::kDirections of n directions (the chunking policy of every AD driver).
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
