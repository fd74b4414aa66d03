#pragma once
// Real-time iteration SQP (Diehl's RTI, ACADO's and acados's scheme) on the
// multiple-shooting OCP, in the tangent space of the state manifold:
//
//   prepare():   linearize at the current guess -- RK4 with sensitivities per
//                interval, Gauss-Newton cost Hessians, constraint Jacobians --
//                build the stage-wise QP in (dx, du) and, with the active set
//                predicted from the previous solution, factorize it (Riccati);
//                nothing here needs the new state.
//   feedback(x): embed dx_0 = x (-) x_0, one forward sweep of the feedback laws,
//                check the predicted active set (primal and dual feasibility);
//                if it was wrong, solve the QP exactly with the interior point
//                method.  Update the guess and return u_0.
//   shift():     move the guess one interval ahead (ACADO's shift: the last
//                input repeated, the last state simulated).
//
// solve() iterates the same linearization to convergence (SQP with an l1
// merit line search) for comparison with the converged optimum.  Nothing in
// prepare(), feedback() or shift() allocates.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "backends/nlp_summary.hpp"
#include "backends/qp/ocp_qp.hpp"
#include "backends/qp/active_set_riccati.hpp"
#include "core/manifold.hpp"
#include "core/ocp.hpp"
#include "core/option_table.hpp"
#include "integrators/rk4.hpp"

namespace ocplab::backends::rti {

struct RtiOptions {
  std::string qp_solver = "structured";  // structured (Riccati IPM) | condensed (dense baseline)
  qp::QpSolverOptions qp{};
  integrators::Rk4Options rk4{};
  /// Feedback by one forward sweep when the active set predicted from the
  /// previous solution is confirmed (structured solver only).
  bool predict_active_set = true;
  /// Primal-dual active-set corrections of the input bounds (one Riccati
  /// recursion each) before falling back to the interior point method.
  int max_active_set_iterations = 4;
  /// When the predicted active set fails at the predicted state, the preparation
  /// solves the QP there by the interior point method and takes its active set
  /// (the feedback then starts from it; structured only).
  bool seed_active_set = true;
  /// Corrections of the seeded active set (at the predicted state, in the
  /// preparation: they cost no feedback time).  The obstacle at N = 200 needs up
  /// to 6 (4 left one or two interior point ticks at N = 150 and 200).
  int seed_active_set_iterations = 12;
  /// The feedback's interior point fallback starts from the preparation's solution
  /// at the predicted state (else cold).
  bool warm_start_qp = true;
  /// The sweep's KKT residual must be below this times qp::kkt_scale (the largest of
  /// 1 and the QP's gradients), else the interior point method solves the QP.
  double fast_path_kkt_tolerance = 1e-8;
  double levenberg = 0.0;  // added to the diagonal of the Gauss-Newton Hessian (>= 0)
  /// Feedback deadline [s] (0 = none): a feedback that would end later applies the
  /// shifted previous solution instead (status timeout, source shifted_previous);
  /// the interior point fallback is stopped at the deadline.
  double feedback_deadline_s = 0.0;
  // Iterating to convergence (solve()).
  int sqp_max_iterations = 100;
  double sqp_tolerance = 1e-9;  // on the step (inf-norm) and the constraint violation
  double armijo = 1e-4;
  int max_line_search = 30;
  /// The table's checks, then qp and rk4's own, then the cross-field rules.
  [[nodiscard]] bool is_valid(std::string* error) const;
};

/// The text options of rti (`planner.options`, `--option rti.key=value`): every
/// member that a user sets, by its option name (docs/options.md).
const core::OptionTable<RtiOptions>& rti_option_table();

/// Where a returned control came from (DESIGN.md status taxonomy).  relaxed: the
/// QP was infeasible and its state-bound and path rows were made soft at a high
/// price (elastic mode), so the control is the least-violation solution, still in
/// closed loop; shifted_previous and safe_fallback are open loop.
enum class ControlSource { optimal, shifted_previous, safe_fallback, relaxed };
const char* to_string(ControlSource source);
/// shifted_previous or safe_fallback: the control is not a solution at the measured state.
[[nodiscard]] inline bool is_open_loop(ControlSource s) {
  return s == ControlSource::shifted_previous || s == ControlSource::safe_fallback;
}
/// The price of the rows relaxed after an infeasible QP (L1, L2): far above the
/// multipliers of the thesis's problems, so the relaxed QP violates as little as it can.
inline constexpr double kRelaxedL1 = 1e4;
inline constexpr double kRelaxedL2 = 1e2;

struct PrepareInfo {
  core::StatusCode status = core::StatusCode::success;
  core::NanOrigin nan_origin = core::NanOrigin::none;
  bool fast_path = false;  // the predicted active set was factorized
  int predicted_active = 0;
  int active_set_iterations = 0;  // Riccati factorizations spent on the active set
  int seed_qp_iterations = 0;     // interior point iterations of the seeding solve (0: none)
  double linearization_s = 0.0;   // sensitivities, cost and constraint derivatives
  double factorization_s = 0.0;   // active-set Riccati iterations at the predicted state
  const char* message = "";
};

struct FeedbackInfo {
  core::StatusCode status = core::StatusCode::success;
  core::NanOrigin nan_origin = core::NanOrigin::none;
  ControlSource source = ControlSource::optimal;
  bool fast_path = false;    // solved by Riccati sweeps on the predicted/corrected active set (soft rows included)
  int qp_iterations = 0;     // interior point iterations (0 on the fast path)
  double kkt = 0.0;          // QP KKT residual (inf-norm)
  double objective = 0.0;    // QP objective
  double max_slack = 0.0;    // largest slack of a soft row in the QP solution
  const char* message = "";
};

/// Faults injected into the next feedback only (the fault-injection tests and
/// `ocplab montecarlo`): the QP solve fails, or the computer stalls for stall_s
/// before the feedback completes (counted against the deadline).
struct InjectedFault {
  bool qp_failure = false;
  double stall_s = 0.0;
};

struct SqpResult {
  core::StatusCode status = core::StatusCode::success;
  int iterations = 0;
  double cost = 0.0;
  double step = 0.0;       // last step's inf-norm
  double violation = 0.0;  // defects, bounds and path constraints
  std::vector<IterationRecord> log;
  std::string message;
};

class RtiSqp {
 public:
  /// The OCP must outlive the solver; its references, parameters, x0 and bounds
  /// are read at every prepare()/feedback() (a model switch by parameters needs
  /// nothing else).  Throws core::ValidationError for options or unsupported OCPs.
  RtiSqp(const core::Ocp& ocp, const RtiOptions& options = {});
  ~RtiSqp();
  RtiSqp(const RtiSqp&) = delete;
  RtiSqp& operator=(const RtiSqp&) = delete;

  /// Why this OCP cannot be solved by RTI ("" when it can).
  static std::string unsupported(const core::Ocp& ocp);

  // Initialization of the guess.
  void initialize_from_reference();                         // x_k = x_ref_k, u_k = u_ref_k
  void initialize_from_bounds(const Eigen::VectorXd& x0);  // ACADO auto-initialization (Sec. 5.5.3)
  void initialize(const core::Trajectory& guess);           // previous solution or a plan
  void shift();

  PrepareInfo prepare();
  /// u0 (nu) receives the control; it is usable whatever the status.
  FeedbackInfo feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0);
  /// Applies to the next feedback() only.
  void inject_fault(const InjectedFault& fault) { fault_ = fault; }

  /// Iterates to convergence from the current guess with x_0 fixed to x0.
  SqpResult solve(const Eigen::VectorXd& x0);

  [[nodiscard]] const Eigen::MatrixXd& states() const { return xs_; }  // nx x (N+1)
  [[nodiscard]] const Eigen::MatrixXd& inputs() const { return us_; }  // nu x N
  [[nodiscard]] core::Trajectory trajectory() const;
  /// The QP of the last prepare() (x0 embedded after feedback()) and its solution.
  [[nodiscard]] const qp::OcpQp& qp() const { return qp_; }
  [[nodiscard]] const qp::OcpQpSolution& qp_solution() const { return sol_; }
  [[nodiscard]] const core::Ocp& ocp() const { return ocp_; }
  [[nodiscard]] const RtiOptions& options() const { return options_; }
  /// Cost of the current guess (the OCP's objective).
  [[nodiscard]] double cost() const;
  /// Largest continuity defect of the guess (inf-norm, tangent coordinates),
  /// the initial-state mismatch included.
  [[nodiscard]] double max_defect();

 private:
  struct Term;
  bool linearize();
  void set_bounds();
  bool factorize_predicted();
  // degenerate: a row the factorization dropped (ActiveSetRiccati::dropped_rows)
  // is violated, which no change of the row states can fix: the interior point
  // method solves the QP.
  enum class Verdict { confirmed, changed, degenerate };
  Verdict verify_fast_solution(bool update);
  bool active_set_iterations(const Eigen::Ref<const Eigen::VectorXd>& dx0, int limit, int* count = nullptr);
  void record_active_set(const qp::OcpQpSolution& sol);
  void apply_step(double alpha);
  /// The l1 merit of solve(), whose initial-state term is measured against x0.
  [[nodiscard]] double merit(const Eigen::MatrixXd& xs, const Eigen::MatrixXd& us, const Eigen::VectorXd& x0, double rho,
                             double* violation);
  void safe_control(Eigen::Ref<Eigen::VectorXd> u0) const;

  const core::Ocp& ocp_;
  RtiOptions options_;
  core::TangentSpace tangent_;
  integrators::Rk4 rk4_;
  int n_, nx_, ndx_, nu_;
  std::unique_ptr<qp::QpSolver> qp_solver_;
  // Elastic mode: every state-bound and path row soft (soft rows at their own price,
  // the others at kRelaxedL1/L2), solved when qp_ is infeasible.  Sized once.
  qp::OcpQp elastic_qp_;
  qp::OcpQpSolution elastic_sol_;
  std::unique_ptr<qp::QpSolver> elastic_solver_;
  /// Solves the elastic copy of qp_ into sol_ (slacks left in elastic_sol_); false if it fails too.
  bool solve_relaxed(FeedbackInfo& info);
  InjectedFault fault_{};
  qp::ActiveSetRiccati riccati_;
  qp::OcpQp qp_;
  qp::OcpQpSolution sol_;
  // The QP's solution at the predicted state (dx0 = 0) from the preparation: the
  // feedback's interior point fallback starts there.
  qp::OcpQpSolution prepared_sol_;
  bool prepared_sol_ok_ = false;

  Eigen::MatrixXd xs_, us_;          // the guess
  Eigen::MatrixXd xs_trial_, us_trial_;
  bool has_solution_ = false;        // a QP solution updated the guess since initialization
  bool prepared_ = false;
  bool fast_ready_ = false;
  double kkt_scale_ = 1.0;  // qp::kkt_scale of the prepared QP
  bool qp_ok_ = false;               // the last linearization was finite
  // Predicted active set, per stage: -1 (lower bound active), 0, +1 (upper) for
  // every input, tangent state component and path row; a soft row may also be
  // -2 / +2: its lower / upper side violated with a positive slack, priced by its
  // exact penalty (smooth there: a penalty row of the Riccati recursion).
  std::vector<Eigen::VectorXi> active_u_, active_x_, active_g_;
  // Each state-bound and path row's entry in qp_.idxs per stage (-1: hard).
  std::vector<Eigen::VectorXi> soft_row_x_, soft_row_g_;
  void clear_active_set();

  // Linearization workspace.
  std::vector<std::unique_ptr<Term>> stage_terms_, terminal_terms_;
  std::vector<int> path_rows_;  // path-constraint rows per stage
  Eigen::VectorXd phi_, zero_u_, dx0_, xtmp_;
  Eigen::MatrixXd fx_, fu_, tmp_nx_ndx_, hxx_, hux_, huu_, jcx_, jcu_;
  Eigen::VectorXd gx_, gu_, gc_;
};

}  // namespace ocplab::backends::rti
