#pragma once
// Direct single shooting of a core::Ocp: the condensed NLP over the inputs only.
//
// Variables  z = [u_0, u_1, ..., u_{N-1}]  (N nu; bounded by the input bounds).
// The states are a function of z: x_0 is the initial state and
// x_{k+1} = Phi_k(x_k, u_k) (RK4 over dt_k), so there are no continuity
// defects.  Constraints, stage by stage, k = 0..N:
//   the state bounds of x_k that are finite (k >= 1; at k = N a goal component
//   held by the bounds in multiple shooting is an equality row here),
//   the path constraints of stage k (<= 0),
// and last the goal rows of a quaternion goal (= 0).
// The Jacobian is block lower triangular and dense below the diagonal: x_k
// depends on u_0 .. u_{k-1}.  It is built from the forward sensitivities
// S_{k+1} = [A_k S_k, B_k]; the objective's gradient by the adjoint
// recursion.  Costs O(N^2 nx^2 nu) per Jacobian, which is why the condensed
// NLP is for small problems (the nlopt-slsqp backend).  No Hessian: solvers
// use quasi-Newton.  The last simulation is cached, so an objective, its
// gradient and the constraints at one point integrate once; the cache is keyed
// on z only, so the OCP (initial state, parameters, time steps) must not change
// while the NLP object is in use (the backends build one per solve).
#include <Eigen/Core>
#include <vector>

#include "backends/transcription/stage_terms.hpp"
#include "backends/transcription/transcription.hpp"
#include "integrators/rk4.hpp"

namespace ocplab::backends::transcription {

class SingleShootingNlp : public Transcription {
 public:
  SingleShootingNlp(const core::Ocp& ocp, const integrators::Rk4Options& rk4 = {});

  [[nodiscard]] std::string name() const override { return "single_shooting"; }
  [[nodiscard]] int num_variables() const override { return n_ * nu_; }
  [[nodiscard]] int num_constraints() const override { return ng_; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
              std::span<double> g_u) const override;
  void initial_guess(std::span<double> z) const override;
  bool objective(std::span<const double> z, double& f) override;
  bool gradient(std::span<const double> z, std::span<double> grad) override;
  bool constraints(std::span<const double> z, std::span<double> g) override;
  [[nodiscard]] const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> z, std::span<double> values) override;

  void set_guess(const core::Trajectory& guess) override;
  /// The simulated states of z (the guess's states are not variables and are dropped by pack()).
  [[nodiscard]] core::Trajectory trajectory(std::span<const double> z) const override;
  [[nodiscard]] std::vector<double> pack(const core::Trajectory& trajectory) const override;
  [[nodiscard]] std::vector<SoftSide> soft_sides() const override;

 private:
  /// Integrates from x_0 with z's inputs into xs_ (and A_k, B_k with sensitivities);
  /// false when a state is not finite.  Reuses the last result at the same z.
  bool simulate(std::span<const double> z, bool sensitivities) const;
  [[nodiscard]] Eigen::Map<const Eigen::VectorXd> u_of(std::span<const double> z, int k) const {
    return {z.data() + static_cast<std::ptrdiff_t>(k) * nu_, nu_};
  }
  [[nodiscard]] Eigen::VectorXd stage_input(std::span<const double> z, int k) const;
  /// State components with a row at stage k (finite bounds; at N the goal too).
  [[nodiscard]] const std::vector<int>& bounded(int k) const { return k == n_ ? bounded_last_ : bounded_; }

  const core::Ocp& ocp_;
  StageTerms terms_;
  mutable integrators::Rk4 rk4_;
  int n_, nx_, nu_, ng_ = 0;
  std::vector<int> bounded_, bounded_last_;
  std::vector<int> row_of_stage_;  // first row of each stage (N + 1 entries)
  core::SparsityPattern jac_;
  std::vector<double> guess_;
  // The cached simulation.
  mutable std::vector<double> z_cached_;
  mutable bool cached_ = false, cached_sensitivities_ = false;
  mutable Eigen::MatrixXd xs_;                  // nx x (N+1)
  mutable std::vector<Eigen::MatrixXd> a_, b_;  // A_k (nx x nx), B_k (nx x nu)
};

}  // namespace ocplab::backends::transcription
