#include "control/mpc_controller.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "backends/qp/qp_json.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }
}  // namespace

MpcController::MpcController(core::Ocp ocp) : MpcController(std::move(ocp), MpcOptions{}) {}

MpcController::MpcController(core::Ocp ocp, const MpcOptions& options)
    : ocp_(std::make_unique<core::Ocp>(std::move(ocp))), options_(options) {
  rebuild();
}

void set_scheme(MpcOptions& options, const std::string& name, const std::string& field) {
  if (name == "rti") {
    options.scheme = Scheme::rti;
  } else if (name == "sqp") {
    options.scheme = Scheme::sqp;
  } else if (name == "pid" || name == "geometric" || name == "lqr") {
    options.scheme = Scheme::baseline;
    options.baseline.kind = name == "pid" ? BaselineKind::pid : name == "geometric" ? BaselineKind::geometric : BaselineKind::lqr;
  } else if (name != "ipopt" && name != "altro" && name != "nlopt-slsqp") {
    throw core::ValidationError(field, "unknown scheme '" + name +
                                           "' (expected rti, sqp, ipopt, altro, nlopt-slsqp, pid, geometric or lqr)");
  } else {
    options.scheme = Scheme::nlp;
    options.nlp_backend = name;
  }
}

backends::SolverConfig nlp_config(const MpcOptions& options) {
  backends::SolverConfig config;
  config.option_prefix = "controller.options";
  config.options = options.nlp_options;
  if (const double deadline = options.rti.feedback_deadline_s; deadline > 0.0) {
    // The backend's own time limit is the deadline.
    const std::string limit = options.nlp_backend == "altro" ? "max_time_s" : "max_wall_time_s";
    config.options.emplace_back(limit, core::format_number(deadline));
  }
  return config;
}

void MpcController::rebuild() {
  ocp_->validate();
  rti_ = std::make_unique<RtiSqp>(*ocp_, options_.rti);
  nlp_.reset();
  baseline_.reset();
  has_guess_ = false;
  const double deadline = options_.rti.feedback_deadline_s;
  if (options_.scheme == Scheme::sqp && deadline > 0.0)
    throw core::ValidationError("controller.deadline_s", "a deadline needs scheme rti or an NLP backend, not sqp");
  if (options_.scheme == Scheme::nlp) {
    nlp_ = backends::make_solver(options_.nlp_backend, nlp_config(options_));
    const backends::Support s = nlp_->supports(*ocp_);
    if (!s.ok) throw core::ValidationError("controller.scheme", options_.nlp_backend + ": " + s.explanation);
  }
  if (options_.scheme == Scheme::baseline) baseline_ = std::make_unique<BaselineController>(*ocp_, options_.baseline);
  xr_ = Eigen::VectorXd::Zero(ocp_->nx());
  ur_ = Eigen::VectorXd::Zero(ocp_->nu());
  quaternions_ = ocp_->model().quaternion_offsets();
  hint_ = 0;
}

void MpcController::set_reference(core::Trajectory plan) {
  const Eigen::Index m = plan.x.cols();
  if (plan.x.rows() != ocp_->nx() || m < 1)
    throw core::ValidationError("reference.x", "expected " + std::to_string(ocp_->nx()) + " rows and >= 1 column");
  if (static_cast<Eigen::Index>(plan.t.size()) != m)
    throw core::ValidationError("reference.t", "expected one time per state column");
  if (plan.u.size() > 0 && (plan.u.rows() != ocp_->nu() || (plan.u.cols() != m - 1 && plan.u.cols() != m)))
    throw core::ValidationError("reference.u", "expected " + std::to_string(ocp_->nu()) + " rows and M-1 or M columns");
  for (std::size_t i = 1; i < plan.t.size(); ++i)
    if (!(plan.t[i] > plan.t[i - 1])) throw core::ValidationError("reference.t", "times must increase");
  if (!plan.x.allFinite() || !plan.u.allFinite()) throw core::ValidationError("reference", "non-finite entries");
  plan_ = std::move(plan);
  has_plan_ = true;
  hint_ = 0;
}

void MpcController::set_setpoint(const Eigen::VectorXd& x_ref) {
  if (x_ref.size() != ocp_->nx())
    throw core::ValidationError("setpoint", "expected " + std::to_string(ocp_->nx()) + " entries, got " +
                                                std::to_string(x_ref.size()));
  core::require_finite("setpoint", x_ref);
  has_plan_ = false;
  ocp_->set_state_reference(x_ref);
  ocp_->set_input_reference(Eigen::VectorXd::Zero(ocp_->nu()));
}

void MpcController::set_parameters(std::vector<double> parameters) {
  ocp_->set_parameters(std::move(parameters));
  if (baseline_) baseline_->set_parameters(*ocp_);
}

void MpcController::set_problem(core::Ocp ocp) {
  *ocp_ = std::move(ocp);
  rebuild();
  has_plan_ = has_plan_ && plan_.x.rows() == ocp_->nx() && (plan_.u.size() == 0 || plan_.u.rows() == ocp_->nu());
}

std::size_t sample_plan(const core::Trajectory& plan, double t, std::size_t hint, const std::vector<int>& quaternions,
                        Eigen::VectorXd& x) {
  // The state at t, linear between knots (quaternions the short way, renormalized).
  // A sample within kKnotTolerance of a knot is at that knot: clock sums (t + d +
  // (ts - d)) and plan times read from text differ from the knots by rounding, and
  // the held input must not jump to the neighbouring interval because of it.
  constexpr double kKnotTolerance = 1e-9;  // [s]
  const std::vector<double>& pt = plan.t;
  const auto m = pt.size();
  while (hint + 1 < m && pt[hint + 1] <= t + kKnotTolerance) ++hint;
  while (hint > 0 && pt[hint] > t + kKnotTolerance) --hint;
  const std::size_t i = hint;
  const bool inside = i + 1 < m && t > pt[i] + kKnotTolerance;
  const double a = inside ? std::clamp((t - pt[i]) / (pt[i + 1] - pt[i]), 0.0, 1.0) : 0.0;
  const auto ci = static_cast<Eigen::Index>(i);
  x = plan.x.col(ci);
  if (inside) x += a * (plan.x.col(ci + 1) - plan.x.col(ci));
  for (const int q : quaternions) {
    // The shorter way between the two knots' quaternions.
    if (inside && plan.x.col(ci).segment<4>(q).dot(plan.x.col(ci + 1).segment<4>(q)) < 0.0)
      x.segment<4>(q) = plan.x.col(ci).segment<4>(q) - a * (plan.x.col(ci + 1).segment<4>(q) + plan.x.col(ci).segment<4>(q));
    x.segment<4>(q).normalize();
  }
  return i;
}

void MpcController::sample_reference(double t) {
  // Per stage: the plan's state at t + t_k and its input held over the interval.
  for (int k = 0; k <= ocp_->horizon(); ++k) {
    hint_ = sample_plan(plan_, t + ocp_->time_at(k), hint_, quaternions_, xr_);
    const auto ci = static_cast<Eigen::Index>(hint_);
    ocp_->set_state_reference(k, xr_);
    if (k < ocp_->horizon()) {
      if (plan_.u.cols() > 0) {
        // Inputs as planned: held over each interval (zero-order hold), not interpolated.
        ur_ = plan_.u.col(std::min<Eigen::Index>(ci, plan_.u.cols() - 1));
      } else {
        ur_.setZero();
      }
      ocp_->set_input_reference(k, ur_);
    }
  }
}

void MpcController::initialize(const Eigen::VectorXd& x0) {
  if (has_plan_) sample_reference(0.0);
  if (options_.initialization == Initialization::bounds) {
    rti_->initialize_from_bounds(x0);
  } else {
    rti_->initialize_from_reference();
  }
  if (options_.scheme == Scheme::sqp || options_.scheme == Scheme::nlp) {
    guess_ = rti_->trajectory();
    has_guess_ = true;
  }
  if (baseline_) baseline_->reset();
}

PrepareInfo MpcController::prepare(double t) {
  const auto t0 = Clock::now();
  if (has_plan_) sample_reference(t);
  // Moving obstacles where they will be at each stage's time.
  if (ocp_->has_moving_obstacles()) ocp_->set_time_origin(t);
  // The iterated schemes have nothing to prepare without the state.
  prep_ = options_.scheme == Scheme::rti ? rti_->prepare() : PrepareInfo{};
  prep_time_ = seconds_since(t0);
  return prep_;
}

void MpcController::previous_control(Eigen::Ref<Eigen::VectorXd> u0) {
  const Eigen::VectorXd& lo = ocp_->input_lower();
  const Eigen::VectorXd& hi = ocp_->input_upper();
  step_.source = has_guess_ ? ControlSource::shifted_previous : ControlSource::safe_fallback;
  for (int i = 0; i < ocp_->nu(); ++i) {
    // sqp keeps its iterate in the RTI solver (restored after a failed solve), nlp in guess_.
    const double previous = !has_guess_                     ? ocp_->input_reference(0)[i]
                            : options_.scheme == Scheme::sqp ? rti_->inputs()(i, 0)
                                                             : guess_.u(i, 0);
    u0[i] = std::clamp(std::isfinite(previous) ? previous : 0.0, lo[i], hi[i]);
  }
}

void MpcController::solve_feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0) {
  const auto start = Clock::now();
  const InjectedFault fault = fault_;
  fault_ = {};
  const double deadline = options_.rti.feedback_deadline_s;
  step_.source = ControlSource::optimal;
  step_.fast_path = false;
  step_.qp_iterations = 0;
  step_.kkt = std::numeric_limits<double>::quiet_NaN();
  step_.objective = std::numeric_limits<double>::quiet_NaN();
  step_.nan_origin = core::NanOrigin::none;
  auto fail = [&](core::StatusCode code, core::NanOrigin origin, std::string message) {
    step_.status = code;
    step_.nan_origin = origin;
    message_ = std::move(message);
    previous_control(u0);
  };
  if (x0.size() != ocp_->nx()) {
    fail(core::StatusCode::invalid_input, core::NanOrigin::none, "x0 has the wrong size");
    return;
  }
  if (!x0.allFinite()) {
    fail(core::StatusCode::nan_detected, core::NanOrigin::input, "non-finite state");
    return;
  }
  if (fault.qp_failure) {
    fail(core::StatusCode::qp_numerical_failure, core::NanOrigin::none, "injected solver failure");
    return;
  }
  if (deadline > 0.0 && fault.stall_s >= deadline) {
    fail(core::StatusCode::timeout, core::NanOrigin::none, "feedback deadline reached before the solve");
    return;
  }
  auto usable = [](core::StatusCode c) {
    return c == core::StatusCode::success || c == core::StatusCode::acceptable || c == core::StatusCode::max_iterations;
  };
  if (options_.scheme == Scheme::sqp) {
    guess_ = rti_->trajectory();  // restored if the solve fails
    const backends::rti::SqpResult r = rti_->solve(Eigen::VectorXd(x0));
    step_.qp_iterations = r.iterations;
    step_.objective = r.cost;
    if (!r.log.empty()) step_.kkt = r.log.back().dual_infeasibility;
    if (!usable(r.status) || !rti_->inputs().allFinite()) {
      rti_->initialize(guess_);
      fail(r.status, core::NanOrigin::none, "sqp: " + r.message);
      return;
    }
    step_.status = r.status;
    message_ = "sqp: " + r.message;
    u0 = rti_->inputs().col(0);
  } else {
    ocp_->set_initial_state(x0);
    const backends::OcpResult r = nlp_->solve(*ocp_, guess_);
    step_.qp_iterations = r.summary.iterations;
    step_.objective = r.summary.cost;
    step_.kkt = r.summary.kkt;
    const core::Trajectory& t = r.trajectory;
    const bool fits = t.x.rows() == ocp_->nx() && t.x.cols() == ocp_->horizon() + 1 && t.u.rows() == ocp_->nu() &&
                      t.u.cols() == ocp_->horizon() && t.x.allFinite() && t.u.allFinite();
    if (!usable(r.summary.status.code) || !fits) {
      fail(r.summary.status.code, r.summary.status.nan_origin, options_.nlp_backend + ": " + r.summary.status.message);
      return;
    }
    step_.status = r.summary.status.code;
    message_ = options_.nlp_backend + ": " + r.summary.status.message;
    guess_ = t;
    u0 = guess_.u.col(0);
  }
  if (deadline > 0.0 && seconds_since(start) + fault.stall_s > deadline) {
    fail(core::StatusCode::timeout, core::NanOrigin::none, "feedback deadline exceeded");
  }
}

void MpcController::baseline_feedback(const Eigen::Ref<const Eigen::VectorXd>& x0, Eigen::Ref<Eigen::VectorXd> u0) {
  const InjectedFault fault = fault_;
  fault_ = {};
  step_.source = ControlSource::optimal;
  step_.fast_path = true;  // no QP: nothing left the fast path
  step_.qp_iterations = 0;
  step_.kkt = std::numeric_limits<double>::quiet_NaN();
  step_.objective = std::numeric_limits<double>::quiet_NaN();
  step_.nan_origin = core::NanOrigin::none;
  step_.status = core::StatusCode::success;
  message_ = to_string(options_.baseline.kind);
  if (x0.size() != ocp_->nx() || !x0.allFinite() || fault.qp_failure) {
    // What the other schemes do with a failed step: the input reference, clamped.
    step_.status = x0.size() != ocp_->nx() ? core::StatusCode::invalid_input
                   : fault.qp_failure      ? core::StatusCode::qp_numerical_failure
                                           : core::StatusCode::nan_detected;
    if (step_.status == core::StatusCode::nan_detected) step_.nan_origin = core::NanOrigin::input;
    previous_control(u0);
    return;
  }
  const std::span<const double> ref = ocp_->stage_data(0);
  const Eigen::Map<const Eigen::VectorXd> x_ref(ref.data(), ocp_->nx());
  const Eigen::Map<const Eigen::VectorXd> u_ref(ref.data() + ocp_->nx(), ocp_->nu());
  baseline_->compute(x0, x_ref, u_ref, ocp_->input_lower(), ocp_->input_upper(), u0);
  if (baseline_->last_allocation().saturated()) message_ = "saturated";  // (short: no allocation on the clock)
}

const MpcStep& MpcController::feedback(double t, const Eigen::Ref<const Eigen::VectorXd>& x0,
                                       Eigen::Ref<Eigen::VectorXd> u0) {
  if (options_.scheme != Scheme::rti) {
    const auto t0 = Clock::now();
    if (options_.scheme == Scheme::baseline) {
      baseline_feedback(x0, u0);
    } else {
      solve_feedback(x0, u0);
    }
    step_.feedback_s = seconds_since(t0);
    step_.t = t;
    step_.preparation_s = prep_time_;
    step_.linearization_s = 0.0;
    step_.active_set_iterations = 0;
    step_.message = message_.c_str();
    return step_;
  }
  const auto t0 = Clock::now();
  const backends::rti::FeedbackInfo info = rti_->feedback(x0, u0);
  step_.feedback_s = seconds_since(t0);
  step_.t = t;
  step_.status = info.status;
  step_.nan_origin = info.nan_origin;
  step_.source = info.source;
  step_.fast_path = info.fast_path;
  step_.preparation_s = prep_time_;
  step_.linearization_s = prep_.linearization_s;
  step_.active_set_iterations = prep_.active_set_iterations;
  step_.qp_iterations = info.qp_iterations;
  step_.kkt = info.kkt;
  step_.objective = info.objective;
  step_.max_slack = info.max_slack;
  step_.message = info.message;
  return step_;
}

void MpcController::shift() {
  if (options_.scheme == Scheme::baseline) return;  // no guess to shift
  if (options_.scheme != Scheme::nlp) {
    rti_->shift();
    return;
  }
  // The previous solution one interval ahead, the last state and input repeated.
  const int n = ocp_->horizon();
  for (int k = 0; k < n; ++k) guess_.x.col(k) = guess_.x.col(k + 1);
  for (int k = 0; k + 1 < n; ++k) guess_.u.col(k) = guess_.u.col(k + 1);
}

void MpcController::write_qp(const std::string& path) const { qp::write_qp_json_file(rti_->qp(), path); }

}  // namespace ocplab::control
