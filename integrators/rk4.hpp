#pragma once
// Explicit fourth-order Runge-Kutta over one interval of length h (split into
// `substeps` equal steps), with exact forward sensitivities of the discrete map.
//
// Sensitivities are the derivatives of the computed x+ (renormalization of the
// quaternion slices included), obtained by running the same RK4 code on dual
// numbers: they are exact for the discrete map, not an approximation of the
// continuous variational equations.  All buffers are sized in the constructor;
// step() and step_with_sensitivities() never allocate.
#include <Eigen/Core>
#include <span>
#include <string>
#include <tuple>
#include <vector>

#include "core/model.hpp"

namespace ocplab::integrators {

/// How step_with_sensitivities differentiates the discrete map.  Both give the
/// exact derivative of the computed x+ (up to rounding):
///  - ad: the RK4 code run on dual numbers;
///  - variational: the chain rule through the RK4 stages with the model's
///    analytic_jacobian() at each stage point (several times faster);
///  - automatic: variational when the model has an analytic Jacobian, else ad.
enum class Sensitivities { automatic, ad, variational };

struct Rk4Options {
  int substeps = 1;                  // RK4 steps per interval (>= 1)
  bool normalize_quaternions = true;  // renormalize every quaternion slice after each substep
  Sensitivities sensitivities = Sensitivities::automatic;
  /// The variational path in compile-time sizes for the free-flyer's shapes
  /// (nx 13 with nu 6 or 12); false: the generic dynamic-size code for every shape
  /// (the two are tested equal).
  bool fixed_size_kernels = true;
  [[nodiscard]] bool is_valid(std::string* error) const;
};

class Rk4 {
 public:
  /// The model must outlive the integrator.  Throws core::ValidationError on bad options.
  explicit Rk4(const core::Model& model, const Rk4Options& options = {});

  /// x_next = Phi(x, u; p, h).
  void step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
            std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next);

  /// x_next and A = dx_next/dx (nx x nx), B = dx_next/du (nx x nu).
  void step_with_sensitivities(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                               std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next,
                               Eigen::Ref<Eigen::MatrixXd> a, Eigen::Ref<Eigen::MatrixXd> b);

  /// x_next, A, B and the weighted Hessian hess = sum_i lambda_i d2 x_next_i / dz2
  /// with z = [x; u] ((nx + nu) squared), by forward-over-forward AD.  Limited to
  /// nx + nu <= VectorFunction::kMaxHessianInputs; for offline transcriptions.
  void step_second_order(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         std::span<const double> p, double h, const Eigen::Ref<const Eigen::VectorXd>& lambda,
                         Eigen::Ref<Eigen::VectorXd> x_next, Eigen::Ref<Eigen::MatrixXd> a,
                         Eigen::Ref<Eigen::MatrixXd> b, Eigen::Ref<Eigen::MatrixXd> hess);

  [[nodiscard]] const core::Model& model() const { return model_; }
  [[nodiscard]] const Rk4Options& options() const { return options_; }

 private:
  template <class S>
  struct Buffers {
    std::vector<S> x, u, k1, k2, k3, k4, tmp;
  };
  template <class S>
  void integrate(Buffers<S>& w, std::span<const double> p, double h);
  void variational_step(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                        std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next,
                        Eigen::Ref<Eigen::MatrixXd> a, Eigen::Ref<Eigen::MatrixXd> b);
  /// The chain rule through the RK4 stages on the given workspace (fixed-size
  /// matrices for the common shapes, var_ for the others); x0 and s0 hold x+ and S on exit.
  template <class Vec, class Sens>
  void variational_pass(Vec& x0, Vec& xi, Vec& xdot, Vec& acc, Sens& s0, Sens& si, Sens& k, Sens& sacc,
                        const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p, double h);
  template <int NX, int NU>
  void variational_fixed(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& u,
                         std::span<const double> p, double h, Eigen::Ref<Eigen::VectorXd> x_next,
                         Eigen::Ref<Eigen::MatrixXd> a, Eigen::Ref<Eigen::MatrixXd> b);
  // Workspace of the variational path (sized in the constructor).
  // Sensitivities are row-major so that the model's sparse Jacobian rows
  // combine whole rows of S.
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  struct Variational {
    Eigen::VectorXd x0, xi, xdot, acc;
    RowMatrix s0, si, k, sacc;
    Eigen::MatrixXd fx, fu;
    std::vector<int> row_start, cols;  // CSR pattern of fx (empty: dense)
  } var_;
  bool use_variational_ = false;
  /// The buffers of scalar type S, sized on first use (the second-order ones are
  /// large and only offline code needs them).
  template <class S>
  Buffers<S>& buffers() {
    Buffers<S>& w = std::get<Buffers<S>>(buffers_);
    if (static_cast<int>(w.x.size()) != nx_) {
      for (auto* v : {&w.x, &w.k1, &w.k2, &w.k3, &w.k4, &w.tmp}) v->resize(static_cast<std::size_t>(nx_));
      w.u.resize(static_cast<std::size_t>(nu_));
    }
    return w;
  }

  const core::Model& model_;
  Rk4Options options_;
  int nx_;
  int nu_;
  std::vector<int> quaternions_;
  std::tuple<Buffers<double>, Buffers<core::Dual20>, Buffers<core::Dual28>, Buffers<core::Dual40>,
             Buffers<core::Dual20x2>, Buffers<core::Dual28x2>>
      buffers_;
};

}  // namespace ocplab::integrators
