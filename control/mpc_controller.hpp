#pragma once
// NMPC on top of the real-time iteration (DESIGN.md "MpcController"):
//
//   prepare(t)          references for the window starting at t, then the RTI
//                       preparation (everything that does not need the state);
//   feedback(t, x) -> u the time-critical part, timed;
//   shift()             the guess one sample ahead.
//
// References come from a plan (a core::Trajectory: states sampled at t + t_k,
// linear in time, quaternions normalized; inputs held over each interval as
// planned; the end held: Sec. 5.6) or a set point.  A model switch by parameters (single -> payload: same dimensions)
// changes nothing else; a dimension change (6 -> 12 inputs) rebuilds the solver
// once through set_problem(), outside the time-critical path.  Every step's
// statistics are kept in last_step(); any step's QP can be written to JSON.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "backends/rti/rti_sqp.hpp"
#include "control/baseline.hpp"
#include "backends/solver.hpp"
#include "core/ocp.hpp"

namespace ocplab::control {

using backends::rti::ControlSource;
using backends::rti::RtiOptions;
using backends::rti::InjectedFault;
using backends::rti::PrepareInfo;
using backends::rti::RtiSqp;

enum class Initialization { reference, bounds };

/// How each control step solves the OCP (the backend comparison, docs/experiments.md):
///  - rti: one real-time iteration, split into preparation and feedback (the default);
///  - sqp: the same SQP iterated to convergence at the measured state, all of it feedback;
///  - nlp: a general NLP backend (make_solver: ipopt, altro, nlopt-slsqp) solves the
///    OCP at the measured state from the shifted previous solution.
///  - baseline: no OCP solve; a baseline controller (control/baseline.hpp: pid,
///    geometric, lqr) computes the input from the measured state and the same
///    reference at t (stage 0 of the sampled reference: the plan's state and input).
/// The iterated schemes apply the shifted previous solution when the solve fails
/// or passes the deadline (nlp backends get the deadline as their time limit).
enum class Scheme { rti, sqp, nlp, baseline };

struct MpcOptions {
  RtiOptions rti{};
  Initialization initialization = Initialization::bounds;  // ACADO's auto-initialization by default
  Scheme scheme = Scheme::rti;
  std::string nlp_backend = "ipopt";  // with Scheme::nlp: a make_solver() id
  /// With Scheme::nlp: the backend's options (errors name controller.options.<key>).
  std::vector<std::pair<std::string, std::string>> nlp_options;
  /// With Scheme::baseline: which one and its gains.
  BaselineOptions baseline{};
};

/// "rti", "sqp", an NLP backend id (ipopt, altro, nlopt-slsqp) or a baseline (pid,
/// geometric, lqr) -> the options' scheme and backend; ValidationError(field, ...) for anything else.
void set_scheme(MpcOptions& options, const std::string& name, const std::string& field = "controller.scheme");

/// The NLP scheme's backend configuration: controller.options, and the feedback
/// deadline as the backend's own time limit.
backends::SolverConfig nlp_config(const MpcOptions& options);

/// A plan's state at time t (linear between knots, quaternions at `quaternions` the
/// short way and renormalized; held before the first and after the last knot) into
/// x (sized nx: no allocation).  `hint` is where the search starts (the previous
/// call's result); returns the interval t lies in (its held input's column).
std::size_t sample_plan(const core::Trajectory& plan, double t, std::size_t hint, const std::vector<int>& quaternions,
                        Eigen::VectorXd& x);

/// One control step's statistics (the thesis's Figs. 6.5 and 6.13 and more).
struct MpcStep {
  double t = 0.0;
  core::StatusCode status = core::StatusCode::success;
  core::NanOrigin nan_origin = core::NanOrigin::none;
  ControlSource source = ControlSource::optimal;
  bool fast_path = false;
  double feedback_s = 0.0;     // fd: x0 in, u0 out
  double preparation_s = 0.0;  // the preparation that preceded this feedback
  double linearization_s = 0.0;
  int qp_iterations = 0;
  int active_set_iterations = 0;
  double kkt = 0.0;
  double objective = 0.0;
  double max_slack = 0.0;  // largest slack of a soft constraint in the step's QP (controller.soft)
  const char* message = "";
};

class MpcController {
 public:
  explicit MpcController(core::Ocp ocp);  // default options (not a default argument: GCC 12 warns on its temporary)
  MpcController(core::Ocp ocp, const MpcOptions& options);
  MpcController(const MpcController&) = delete;
  MpcController& operator=(const MpcController&) = delete;

  [[nodiscard]] const core::Ocp& ocp() const { return *ocp_; }
  [[nodiscard]] const RtiSqp& solver() const { return *rti_; }
  /// Whether a step solves solver().qp() (schemes rti and sqp; an NLP backend does not).
  [[nodiscard]] bool solves_qp() const { return options_.scheme == Scheme::rti || options_.scheme == Scheme::sqp; }
  /// The baseline controller (Scheme::baseline), else null.
  [[nodiscard]] const BaselineController* baseline() const { return baseline_.get(); }
  [[nodiscard]] int nu() const { return ocp_->nu(); }
  [[nodiscard]] int nx() const { return ocp_->nx(); }

  /// Tracks a plan (x: nx x M, u: nu x (M-1) or nu x M, t: M increasing times).
  void set_reference(core::Trajectory plan);
  /// Tracks a constant state (input reference zero).
  void set_setpoint(const Eigen::VectorXd& x_ref);
  /// Model switch with unchanged dimensions (e.g. grasping a payload).
  void set_parameters(std::vector<double> parameters);
  /// Model switch with other dimensions: a new OCP, the solver rebuilt (allocates).
  void set_problem(core::Ocp ocp);
  /// The guess for the first step, from x0 and the references.
  void initialize(const Eigen::VectorXd& x0);

  /// Faults for the next feedback only (fault injection, rti_sqp.hpp).
  void inject_fault(const InjectedFault& fault) {
    if (options_.scheme == Scheme::rti) {
      rti_->inject_fault(fault);
    } else {
      fault_ = fault;
    }
  }

  PrepareInfo prepare(double t);
  const MpcStep& feedback(double t, const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0);
  void shift();

  [[nodiscard]] const MpcStep& last_step() const { return step_; }
  /// Writes the QP of the last feedback (x0 embedded) as JSON (qp_json.hpp).
  void write_qp(const std::string& path) const;

 private:
  void sample_reference(double t);
  void rebuild();
  /// The feedback of the iterated schemes (sqp, nlp): a full solve at x0.
  void solve_feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0);
  /// The shifted previous solution's first input (clamped), or the safe control; sets the step's source.
  void previous_control(Eigen::Ref<Eigen::VectorXd> u0);
  /// The feedback of Scheme::baseline.
  void baseline_feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0);

  std::unique_ptr<core::Ocp> ocp_;
  MpcOptions options_;
  std::unique_ptr<RtiSqp> rti_;
  core::Trajectory plan_;
  bool has_plan_ = false;
  std::size_t hint_ = 0;
  std::vector<int> quaternions_;  // the model's quaternion offsets (cached: prepare() must not allocate)
  Eigen::VectorXd xr_, ur_;
  PrepareInfo prep_;
  double prep_time_ = 0.0;
  MpcStep step_;
  // The iterated schemes.
  std::unique_ptr<backends::OcpSolver> nlp_;  // Scheme::nlp
  core::Trajectory guess_;          // the shifted previous solution (sqp and nlp)
  bool has_guess_ = false;
  InjectedFault fault_{};
  std::string message_;
  std::unique_ptr<BaselineController> baseline_;  // Scheme::baseline
};

}  // namespace ocplab::control
