#pragma once
// Direct multiple shooting of a core::Ocp into a sparse core::Nlp.
//
// Variables  z = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N]
// Constraints, stage by stage: for k = 0..N-1 the continuity defect
//   Phi_k(x_k, u_k) - x_{k+1} = 0   (RK4 over dt_k with the OCP's substeps)
// followed by the path constraints of stage k (<= 0), then those of stage N.
// x_0 is fixed to the initial state and the goal fixes components of x_N, both
// through the variable bounds.  Hessian: exact (RK4, costs and constraints by
// forward-over-forward AD) when nx + nu <= 28, otherwise none (quasi-Newton).
#include <memory>
#include <vector>

#include "backends/transcription/stage_terms.hpp"
#include "backends/transcription/transcription.hpp"
#include "integrators/rk4.hpp"

namespace ocplab::backends::transcription {

class MultipleShootingNlp : public Transcription {
 public:
  MultipleShootingNlp(const core::Ocp& ocp, const integrators::Rk4Options& rk4 = {});

  [[nodiscard]] std::string name() const override { return "multiple_shooting"; }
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
  [[nodiscard]] int x_offset(int k) const { return k * (nx_ + nu_); }
  [[nodiscard]] int u_offset(int k) const { return k * (nx_ + nu_) + nx_; }
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> x_of(std::span<const double> z, int k) const {
    return {z.data() + x_offset(k), nx_};
  }
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> u_of(std::span<const double> z, int k) const {
    return {z.data() + u_offset(k), nu_};
  }

  const core::Ocp& ocp_;
  StageTerms terms_;
  integrators::Rk4 rk4_;
  int n_, nx_, nu_, nz_ = 0, ng_ = 0;
  std::vector<int> row_of_stage_;  // first constraint row of each stage (N + 1 entries)
  core::SparsityPattern jac_, hess_;
  std::vector<double> guess_;
};

}  // namespace ocplab::backends::transcription
