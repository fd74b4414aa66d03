#pragma once
// Hermite-Simpson direct collocation (separated form) of a core::Ocp.
//
// Variables per interval k: [x_k, u_k, xm_k, um_k]; then [x_N, u_N].  Inputs are
// continuous piecewise quadratic through u_k, um_k, u_{k+1}.  Constraints per
// interval, with f_j = f(x_j, u_j), h = dt_k:
//   xm_k - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0       (Hermite midpoint)
//   x_{k+1} - x_k - h/6 (f_k + 4 f_m + f_{k+1})  = 0         (Simpson defect)
// then the path constraints of stage k; finally those of stage N.  Each
// interval's stage cost is Simpson's rule over its knot, midpoint and next knot,
// (l(k) + 4 l(m) + l(k+1)) / 6 with the interval's references, where multiple
// shooting charges l(x_k, u_k) for an input held over the interval: both are
// the same per-interval mean of the running cost, so the two transcriptions
// approach the same continuous problem as dt shrinks.
//
// Why Hermite-Simpson (and the separated form): its states are 4th-order
// accurate like RK4 shooting; every nonlinear term is f at a single point, so
// the Lagrangian Hessian is block diagonal over (x_k, u_k) and (xm_k, um_k) and
// the exact Hessian needs only the model's own second derivatives, with no
// integrator in the derivative chain.  Legendre-Gauss-Radau would couple all
// collocation points of an element in dense blocks.
#include <vector>

#include "backends/transcription/stage_terms.hpp"
#include "backends/transcription/transcription.hpp"

namespace ocplab::backends::transcription {

class HermiteSimpsonNlp : public Transcription {
 public:
  explicit HermiteSimpsonNlp(const core::Ocp& ocp);

  [[nodiscard]] std::string name() const override { return "collocation"; }
  [[nodiscard]] int num_variables() const override { return nz_; }
  [[nodiscard]] int num_constraints() const override { return ng_; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
              std::span<double> g_u) const override;
  void initial_guess(std::span<double> z) const override;
  bool objective(std::span<const double> z, double& f) override;
  bool gradient(std::span<const double> z, std::span<double> grad) override;
  bool constraints(std::span<const double> z, std::span<double> g) override;
  [[nodiscard]] const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> z, std::span<double> values) override;
  [[nodiscard]] bool has_hessian() const override {
    return hessian_mode_ == HessianMode::gauss_newton || terms_.exact_hessian_available();
  }
  [[nodiscard]] const core::SparsityPattern& hessian_structure() const override { return hess_; }
  bool hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
               std::span<double> values) override;

  void set_guess(const core::Trajectory& guess) override;
  [[nodiscard]] core::Trajectory trajectory(std::span<const double> z) const override;
  [[nodiscard]] std::vector<double> pack(const core::Trajectory& trajectory) const override;
  [[nodiscard]] std::vector<SoftSide> soft_sides() const override;

 private:
  // Points: 2k = knot k, 2k+1 = midpoint of interval k (k < N); knot N is point 2N.
  [[nodiscard]] int point_offset(int point) const { return point * (nx_ + nu_); }
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> x_at(std::span<const double> z, int point) const {
    return {z.data() + point_offset(point), nx_};
  }
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> u_at(std::span<const double> z, int point) const {
    return {z.data() + point_offset(point) + nx_, nu_};
  }
  [[nodiscard]] double dt(int k) const { return ocp_.time_steps()[static_cast<std::size_t>(k)]; }
  /// f at every point (values only, or with Jacobians).
  void evaluate_dynamics(std::span<const double> z, bool with_jacobians);

  const core::Ocp& ocp_;
  StageTerms terms_;
  int n_, nx_, nu_, np_, nz_ = 0, ng_ = 0;
  std::vector<int> row_of_stage_;
  core::SparsityPattern jac_, hess_;
  std::vector<double> guess_;
  // Per point: f, df/dx, df/du.
  std::vector<Eigen::VectorXd> f_;
  std::vector<Eigen::MatrixXd> fx_, fu_;
};

}  // namespace ocplab::backends::transcription
