#pragma once
// ALTRO (Howell, Jackson, Manchester 2019; thesis Sec. 4.3): augmented-Lagrangian
// iLQR with an infeasible start and an active-set projection, on the same
// core::Ocp and RK4 discretization as the multiple-shooting transcription.
//
//   outer loop (AL):   lambda <- Pi(lambda + mu c), mu <- min(phi mu, mu_max)   (eqs. 4.61-4.62)
//   inner loop (iLQR): backward pass (Riccati recursion of the Gauss-Newton
//                      expansion of the augmented Lagrangian, eq. 4.58, with
//                      control regularization rho), forward rollout with a
//                      backtracking line search on the expected-improvement ratio
//   infeasible start:  x_{k+1} = Phi(x_k, u_k) (+) s_k with slack inputs s_k,
//                      cost 1/2 s^T R_s s and constraints s_k = 0 (eqs. 4.63-4.65);
//                      once the slacks are small they are dropped by a closed-loop rollout
//   projection:        Newton steps onto the active constraints and the dynamics
//                      (Sec. 4.3.4) with a sparse Cholesky factorization (CHOLMOD)
//
// Everything lives in the tangent space of the state manifold (core::TangentSpace):
// the expansions, gains and value function use ndx = nx - #quaternions error states
// (12 for the free-flyer), and updates are x (+) dx.
//
// The rows of stage k (c <= 0 for inequalities, c = 0 for equalities) are the
// problem's box rows (bounds, the goal's vector components) and general rows
// (obstacles, the goal's quaternion; AltroProblem), plus in the infeasible phase
// the slack rows s_k = 0.  The AL term per row is Powell-Hestenes-Rockafellar's:
// equality lambda c + mu/2 c^2, inequality (max(0, lambda + mu c)^2 - lambda^2) / (2 mu),
// whose multiplier update is exactly eq. 4.61 and whose active rows are those of
// eq. 4.59.  A soft row (core::SoftPenalty) has the closed-form minimum over its slack
// of that term plus the slack's price: a Huber-like term whose multiplier is capped at
// l1 + l2 xi* (derivation at al_term in altro_solver.cpp); its accepted violation is
// not part of c_max but of the cost (and AltroResult::max_slack).
//
// The code: AltroProblem (altro_problem.hpp) is what is built once from the Ocp
// (dimensions, tangent space, constraint rows); StageFunctions (stage_functions.hpp)
// evaluates the stages' costs, rows and dynamics at any point; AltroWorkspace
// (altro_workspace.hpp) holds every mutable array, sized once; this class is the
// algorithm.  The projection (projection.hpp) works on a ProjectionView: the stage
// functions and the iterate, nothing else of the solver.
#include <Eigen/Core>
#include <chrono>
#include <functional>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "backends/altro/altro_problem.hpp"
#include "backends/altro/altro_workspace.hpp"
#include "backends/altro/stage_functions.hpp"
#include "backends/nlp_summary.hpp"
#include "core/option_table.hpp"
#include "core/manifold.hpp"
#include "core/ocp.hpp"
#include "integrators/rk4.hpp"

namespace ocplab::backends::altro {

struct AltroOptions {
  // Table 6.2 of the thesis: iLQR iterations 500, AL iterations 40, C_tol 1e-5, D_tol 1e-4.
  int max_iterations_inner = 500;    // iLQR iterations per AL iteration
  int max_iterations_outer = 40;     // AL iterations
  int max_iterations_total = 2000;   // iLQR iterations over the whole solve
  double constraint_tolerance = 1e-5;  // c_max of the returned trajectory (defects included)
  double cost_tolerance = 1e-4;        // |J_prev - J| that ends an iLQR solve (absolute)
  /// Relative |J_prev - J| / max(1, |J|) that ends the iLQR solves of the early AL
  /// iterations, while c_max is still above projection_switch.
  double cost_tolerance_intermediate = 1e-4;
  double gradient_tolerance = 1e-4;    // mean over k of max_i |d_k,i| / (|u_k,i| + 1)
  double penalty_initial = 1.0;        // mu_0
  double penalty_scaling = 10.0;       // phi (the thesis used 2)
  double penalty_max = 1e8;
  /// Raise the penalty only of rows violated beyond the AL stage's target (else all rows).
  bool penalty_per_row = false;
  bool projection = true;              // active-set projection after the AL stage
  /// The AL stage hands over to the projection once c_max is below this.
  double projection_switch = 1e-3;
  int max_projection_iterations = 10;
  /// Start from the guess's states with slack inputs (yes), or roll the guess's
  /// inputs out from x_0 (no); automatic: slacks only when the OCP has path
  /// constraints (obstacles), where the guess picks the side to pass on.
  enum class InfeasibleStart { automatic, yes, no };
  InfeasibleStart infeasible_start = InfeasibleStart::automatic;
  double slack_weight = 1e-2;          // R_s = slack_weight I
  /// The infeasible phase ends (slacks dropped) once every slack is below this.
  double slack_tolerance = 5e-2;
  // Regularization of the backward pass (rho added to Q_uu) and its update rule.
  double regularization_min = 1e-8;
  double regularization_max = 1e8;
  double regularization_scaling = 1.6;
  int max_line_search = 20;
  double line_search_lower = 1e-8;     // accepted ratio of actual to expected improvement
  double line_search_upper = 10.0;
  double max_time_s = 0.0;             // wall-time limit (0 = none)
  bool verbose = false;                // one line per iLQR iteration on stdout
  /// Called after every iLQR iteration (progress display); may be empty.
  std::function<void(const IterationRecord&)> progress{};
  integrators::Rk4Options rk4{};
  /// The table's checks, then the cross-field rules.
  [[nodiscard]] bool is_valid(std::string* error) const;
};

/// The text options of altro (docs/altro.md), by member name; substeps is rk4.substeps.
const core::OptionTable<AltroOptions>& altro_option_table();

struct AltroResult {
  core::StatusCode status = core::StatusCode::success;
  std::string message;
  int outer_iterations = 0;       // AL iterations (both phases)
  int ilqr_iterations = 0;        // backward + forward passes (both phases)
  int infeasible_iterations = 0;  // of which with slack inputs
  int projection_iterations = 0;  // Newton steps of the projection
  double cost = 0.0;              // the OCP's objective at the returned trajectory (soft penalties included)
  double c_max = 0.0;             // hard constraints and dynamics defects
  double max_slack = 0.0;         // the soft constraints' largest accepted violation
  double penalty = 0.0;           // final mu
  double gradient = 0.0;          // last iLQR gradient measure
  double time_ilqr_s = 0.0, time_projection_s = 0.0;
  std::vector<IterationRecord> log;
};

class ActiveSetProjection;

class AltroSolver {
 public:
  /// The OCP must outlive the solver.  Throws core::ValidationError for bad
  /// options or an unsupported problem.
  AltroSolver(const core::Ocp& ocp, const AltroOptions& options = {});
  ~AltroSolver();
  AltroSolver(const AltroSolver&) = delete;
  AltroSolver& operator=(const AltroSolver&) = delete;

  /// Why ALTRO cannot solve this OCP ("" when it can).
  static std::string unsupported(const core::Ocp& ocp);

  /// Sets the starting point: with an infeasible start the guess's states
  /// (x_0 replaced by the initial state) and inputs plus the slacks that make
  /// them consistent; otherwise the guess's inputs rolled out from x_0.
  /// Multipliers are reset to zero and the penalty to penalty_initial.
  void initialize(const core::Trajectory& guess);
  /// Starts from a previous solution's inputs (rolled out, no slacks), multipliers
  /// (multipliers() of that solve) and penalty.
  void initialize_warm(const core::Trajectory& previous, std::span<const double> multipliers, double penalty);

  AltroResult solve();

  // The iterate.
  [[nodiscard]] const Eigen::MatrixXd& states() const { return iterate().x; }  // nx x (N+1)
  [[nodiscard]] Eigen::MatrixXd inputs() const {  // nu x N
    return iterate().w.topLeftCorner(problem_.nu(), problem_.horizon());
  }
  [[nodiscard]] core::Trajectory trajectory() const;
  [[nodiscard]] bool infeasible_phase() const { return slack_count() > 0; }
  /// All multipliers, stage by stage (box rows then general rows), slacks excluded.
  [[nodiscard]] std::vector<double> multipliers() const;
  [[nodiscard]] int multiplier_count() const;

  // Pieces of the algorithm, public for tests.
  /// The largest row penalty.
  [[nodiscard]] double penalty() const { return mu_; }
  /// Sets every row's penalty.
  void set_penalty(double mu);
  /// mu_i <- min(phi mu_i, mu_max) for the rows violated by more than threshold
  /// (only the slack rows in the infeasible phase); mu = the largest.
  void grow_penalties(double threshold);
  /// Augmented Lagrangian of the current iterate (also refreshes the constraint values).
  double augmented_lagrangian();
  /// The augmented Lagrangian's stage-k term at (x, w) (w: nw entries; k = N ignores w).
  double stage_lagrangian(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w);
  /// Expansions and dynamics Jacobians at the current iterate (all stages).
  bool expand();
  [[nodiscard]] const StageExpansion& expansion(int k) const { return factors(k).e; }
  /// One Riccati recursion with regularization rho; false if Q_uu is not positive definite.
  bool backward_pass(double rho);
  /// The last backward pass's step of x_0's free components (AltroProblem::free_initial();
  /// empty when x_0 is fixed): the rollout starts from x_0 + alpha step.
  [[nodiscard]] const Eigen::VectorXd& free_initial_step() const { return phase_->initial.step; }
  /// Expected change of the AL for step length alpha from the last backward pass.
  [[nodiscard]] double expected_change(double alpha) const { return alpha * dv1_ + alpha * alpha * dv2_; }
  /// Rolls out the feedback law with step alpha into the trial iterate; returns its
  /// AL (inf when the rollout is not finite).
  double rollout(double alpha);
  void accept_trial();
  /// lambda <- Pi(lambda + mu c) for every row at the current iterate (eq. 4.61).
  void update_multipliers();
  /// Largest violation of the stage constraints (slack rows included; a soft row's
  /// relaxed residual max(0, c - xi*), see al_term); dynamics are exact along a rollout.
  double constraint_violation();
  /// Largest violation of the hard rows (the slack rows included) at the last values.
  [[nodiscard]] double hard_violation() const;
  /// Largest dynamics defect |Phi(x_k, u_k) (-) x_{k+1}| (tangent, inf-norm), x_0 included.
  double max_defect();
  /// x_next = Phi_k(x, u) (+) s, w = [u; s] (the discrete dynamics of the current phase).
  void dynamics(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w,
                Eigen::Ref<Eigen::VectorXd> x_next);
  [[nodiscard]] int nz() const { return problem_.ndx() + nw(); }
  [[nodiscard]] int nw() const { return phase_->nw; }
  [[nodiscard]] int ndx() const { return problem_.ndx(); }
  [[nodiscard]] const core::TangentSpace& tangent() const { return problem_.tangent(); }
  [[nodiscard]] const AltroOptions& options() const { return options_; }
  /// Multipliers of stage k: box rows (then the slack rows in the infeasible
  /// phase), then general rows (for tests).
  [[nodiscard]] Eigen::VectorXd stage_multipliers(int k) const;
  /// Drops the slacks by a closed-loop rollout with the last gains (ends the infeasible phase).
  bool drop_slacks();

 private:
  static const AltroOptions& validated(const AltroOptions& options);
  /// Selects the feasible phase (w = u) or the infeasible one (w = [u; s]); the
  /// phase starts without gains.
  void enter_phase(bool slacks);
  [[nodiscard]] int slack_count() const { return phase_->nw - problem_.nu(); }  // ns
  [[nodiscard]] Iterate& iterate() { return phase_->iterate; }
  [[nodiscard]] const Iterate& iterate() const { return phase_->iterate; }
  [[nodiscard]] StageFactors& factors(int k) { return phase_->stages[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const StageFactors& factors(int k) const { return phase_->stages[static_cast<std::size_t>(k)]; }
  [[nodiscard]] StageRows& rows(int k) { return workspace_.rows[static_cast<std::size_t>(k)]; }
  [[nodiscard]] const StageRows& rows(int k) const { return workspace_.rows[static_cast<std::size_t>(k)]; }

  /// The Newton step of x_0's free components on the value function V_0 of the recursion
  /// just finished (into phase_->initial, its expected change into dv1_, dv2_); false if
  /// its Hessian is not positive definite.
  bool step_free_initial(double rho);
  /// Adds the AL terms of stage k's rows (values at the iterate's (x, w) computed
  /// here) to its expansion.
  void expand_rows(int k, const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& w);
  /// Refreshes the row values at the current iterate.
  void refresh_constraints();
  /// Per stage and row, the shift of the projection: a soft row's value where its
  /// multiplier is at its cap (xi* > 0), else 0.
  void soft_shifts(std::vector<RowValues>& shifts) const;
  /// Largest slack input of the iterate.
  [[nodiscard]] double max_slack() const;
  enum class AlEnd { converged, penalty_limit, iterations, failed };
  /// AL outer iterations until c_max <= target (or a limit); c and gradient are updated.
  AlEnd run_al(double target, AltroResult& result, double& c, double& gradient);
  /// The projection; on failure the iterate is restored and note says why.
  bool try_projection(AltroResult& result, std::string& note);
  /// The projection, and after each failure more AL iterations and another try, while
  /// the AL converges; whether a projection succeeded.
  bool project_with_fallback(AlEnd& end, AltroResult& result, double& c, double& gradient, std::string& note);
  /// The status and message of a solve that did not fail.
  void conclude(AltroResult& result, AlEnd end, bool projected, const std::string& note) const;
  /// One iLQR solve with the multipliers and penalties fixed; returns the final AL
  /// (failed: result's status and message say why).
  double ilqr(double cost_tolerance, bool relative, AltroResult& result, double& gradient, bool& failed);
  /// Backtracking from the AL value j on the ratio of actual to expected change: the
  /// accepted trial's AL, its alpha and index; false if none is accepted.
  bool line_search(double j, double& j_new, double& alpha, int& trials);
  [[nodiscard]] double gradient_measure() const;
  [[nodiscard]] bool out_of_time() const;
  void record(AltroResult& result, double objective, double violation, double gradient, int trials, double alpha);

  AltroOptions options_;
  AltroProblem problem_;
  StageFunctions functions_;
  AltroWorkspace workspace_;
  PhaseWorkspace* phase_ = nullptr;    // workspace_.feasible or *workspace_.infeasible
  double mu_ = 1.0, mu_slack_ = 1.0;  // largest penalty of the constraint rows; the slack rows' penalty
  double dv1_ = 0.0, dv2_ = 0.0;       // expected change alpha dv1 + alpha^2 dv2 of the last backward pass
  std::chrono::steady_clock::time_point start_{};
  std::unique_ptr<ActiveSetProjection> projection_;
  std::vector<RowValues> projection_shifts_;
};

}  // namespace ocplab::backends::altro
