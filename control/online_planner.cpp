#include "control/online_planner.hpp"

#include <algorithm>
#include <cmath>

#include "control/flight.hpp"
#include "control/mpc_controller.hpp"
#include "control/tracking.hpp"
#include "control/plan_output.hpp"
#include "core/interrupt.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;
using Clock = std::chrono::steady_clock;

double seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }

/// The obstacles as a planner starting at t sees them.
std::vector<core::SphereObstacle> snapshot_at(const std::vector<core::SphereObstacle>& obstacles, double t,
                                              bool predicted) {
  std::vector<core::SphereObstacle> out;
  for (const core::SphereObstacle& o : obstacles) {
    if (predicted || !o.time_varying()) {
      out.push_back(o);
    } else if (o.active_at(t)) {
      out.push_back(core::SphereObstacle::fixed(o.center_at(t), o.radius, o.margin, o.clearance));
    }
  }
  return out;
}

}  // namespace

OnlinePlanner::OnlinePlanner(Scenario scenario) : scenario_(std::move(scenario)) {
  const Scenario::Simulation::Online& o = scenario_.simulation.online;
  if (scenario_.simulation.reference != Scenario::Simulation::Reference::online) {
    throw core::ValidationError("simulation.reference", "the online planner needs reference online");
  }
  if (!(o.dt > 0.0) || !(o.min_horizon_s >= o.dt)) {
    throw core::ValidationError(field_of(scenario_, "simulation.online.min_horizon_s"),
                                "must be at least simulation.online.dt (" + core::format_number(o.dt) + " s)");
  }
  arrival_ = (scenario_.knots - 1) * scenario_.dt;
  // The backend and its options are checked now, not in flight.
  (void)backends::make_solver(o.backend, planner_config(scenario_, o.backend, o.transcription));
}

OnlinePlanner::~OnlinePlanner() { stop(); }

void OnlinePlanner::stop() {
  if (!in_flight_) return;
  stop_.store(true);
  if (future_.valid()) future_.wait();
  in_flight_ = false;
  stop_.store(false);
  if (!plans_.empty() && plans_.back().outcome.empty()) plans_.back().outcome = "superseded";
}

double OnlinePlanner::timeout() const {
  const Scenario::Simulation::Online& o = scenario_.simulation.online;
  if (o.timeout_s > 0.0) return o.timeout_s;
  return o.period_s > 0.0 ? o.period_s : std::numeric_limits<double>::infinity();
}

Scenario OnlinePlanner::request(double t, const Eigen::VectorXd& x) const {
  const Scenario::Simulation::Online& o = scenario_.simulation.online;
  Scenario s = scenario_;
  const double horizon = std::max(arrival_ - t, o.min_horizon_s);
  const int intervals = std::max(1, static_cast<int>(std::ceil(horizon / o.dt - 1e-9)));
  s.knots = intervals + 1;
  s.dt = horizon / intervals;
  s.initial_state = x;
  s.obstacles = snapshot_at(scenario_.obstacles, t, o.obstacles == "predicted");
  s.planner.backend = o.backend;
  s.planner.transcription = o.transcription;
  if (o.backend != scenario_.planner.backend) s.planner.options.clear();  // they belong to the scenario's backend
  return s;
}

OnlinePlanner::Solved OnlinePlanner::solve(const Scenario& request, const core::Trajectory& guess, double t0) const {
  const auto start = Clock::now();
  Solved out;
  try {
    core::Ocp ocp = problems::build_planning_ocp(request);
    ocp.set_time_origin(t0);  // predicted obstacles where they will be
    ocp.validate();
    core::Trajectory g;
    if (guess.x.cols() >= 2) {
      // The plan in use, resampled on the new grid (its end held beyond it).
      const std::vector<int> quaternions = ocp.model().quaternion_offsets();
      g.t.resize(static_cast<std::size_t>(ocp.horizon()) + 1);
      g.x.resize(ocp.nx(), ocp.horizon() + 1);
      g.u.resize(ocp.nu(), ocp.horizon());
      Eigen::VectorXd xk(ocp.nx());
      std::size_t hint = 0;
      for (int k = 0; k <= ocp.horizon(); ++k) {
        const double tk = ocp.time_at(k);
        g.t[static_cast<std::size_t>(k)] = tk;
        hint = sample_plan(guess, t0 + tk, hint, quaternions, xk);
        g.x.col(k) = xk;
        if (k < ocp.horizon()) g.u.col(k) = guess.u.col(std::min<Eigen::Index>(static_cast<Eigen::Index>(hint), guess.u.cols() - 1));
      }
      g.x.col(0) = request.initial_state;
    } else {
      g = problems::initial_guess(request, ocp);
    }
    auto solver = backends::make_solver(request.planner.backend,
                                        planner_config(request, request.planner.backend, request.planner.transcription));
    out.result = solver->solve(ocp, g);
    for (double& t : out.result.trajectory.t) t += t0;
  } catch (const core::ValidationError& e) {
    // E.g. the measured state inside a hard barrier: this re-plan fails, the flight goes on.
    out.result.summary.status = {core::StatusCode::invalid_input, core::NanOrigin::none, 0, e.what()};
  }
  out.wall_s = seconds(Clock::now() - start);
  return out;
}

backends::OcpResult OnlinePlanner::first_plan(double t, const Eigen::VectorXd& x) {
  const Scenario req = request(t, x);
  Solved s = solve(req, {}, t);
  OnlinePlanRecord rec;
  rec.id = 0;
  rec.t_start = t;
  rec.t_available = t;
  rec.latency_s = s.wall_s;
  rec.trigger = "start";
  rec.status = core::to_string(s.result.summary.status.code);
  rec.iterations = s.result.summary.iterations;
  rec.cost = s.result.summary.cost;
  rec.c_max = s.result.summary.c_max;
  rec.knots = req.knots;
  const bool ok = s.result.summary.status.ok() && s.result.trajectory.x.cols() == req.knots;
  rec.outcome = ok ? "used" : "failed";
  if (ok) {
    rec.t_used = t;
    current_ = s.result.trajectory;
    current_id_ = 0;
    snapshot_ = req.obstacles;
  }
  plans_.push_back(rec);
  return std::move(s.result);
}

std::string OnlinePlanner::trigger(double t, const Eigen::VectorXd& x) const {
  const Scenario::Simulation::Online& o = scenario_.simulation.online;
  if (!o.replan || plans_.empty()) return "";
  const OnlinePlanRecord& last = plans_.back();
  if (o.period_s > 0.0 && t - last.t_start >= o.period_s - 1e-9) return "period";
  const core::Model& model = *scenario_.model.model;
  if (o.deviation_p > 0.0 && current_.x.cols() >= 2) {
    Eigen::VectorXd xp(model.nx());
    (void)sample_plan(current_, t, 0, model.quaternion_offsets(), xp);
    if ((position_of(model, x) - position_of(model, xp)).norm() > o.deviation_p) return "deviation";
  }
  if (o.obstacle_shift > 0.0 && o.obstacles == "snapshot") {
    // What a planner without a motion model would see now against what the plan saw.
    const std::vector<core::SphereObstacle> now = snapshot_at(scenario_.obstacles, t, false);
    if (now.size() != snapshot_.size()) return "obstacle";
    for (std::size_t i = 0; i < now.size(); ++i) {
      if ((now[i].center - snapshot_[i].center).norm() > o.obstacle_shift) return "obstacle";
    }
  }
  return "";
}

void OnlinePlanner::start(double t, const Eigen::VectorXd& x, const std::string& why) {
  const Scenario req = request(t, x);
  OnlinePlanRecord rec;
  rec.id = static_cast<int>(plans_.size());
  rec.t_start = t;
  rec.trigger = why;
  rec.knots = req.knots;
  plans_.push_back(rec);
  pending_snapshot_ = req.obstacles;
  in_flight_ = true;
  wall_start_ = Clock::now();
  missed_s_ = 0.0;
  if (scenario_.simulation.online.synchronous) {
    finished_ = solve(req, current_, t);
    return;
  }
  future_ = std::async(std::launch::async, [this, req, guess = current_, t] {
    // This thread's solver stops at its next iteration when stop() asks; it never
    // calls the process-wide interruption check (the main thread's).
    core::set_thread_stop_flag(&stop_);
    try {
      return solve(req, guess, t);
    } catch (const core::Interrupted&) {
      Solved s;
      s.result.summary.status = {core::StatusCode::internal_error, core::NanOrigin::none, 0, "stopped"};
      return s;
    }
  });
}

std::optional<OnlinePlanner::Solved> OnlinePlanner::collect(double t) {
  OnlinePlanRecord& rec = plans_.back();
  if (scenario_.simulation.online.synchronous) {
    if (t + 1e-9 < rec.t_start + scenario_.simulation.online.latency_s) return std::nullopt;
    std::optional<Solved> s = std::move(finished_);
    finished_.reset();
    s->wall_s = scenario_.simulation.online.latency_s;  // its latency in simulated time
    return s;
  }
  // Ready by t if it took no more than (t - t_start) of wall time: wait at most that long.
  const double budget = (t - rec.t_start) - seconds(Clock::now() - wall_start_);
  const auto wait = std::chrono::duration<double>(std::max(0.0, budget));
  if (future_.wait_for(wait) != std::future_status::ready) {
    missed_s_ = seconds(Clock::now() - wall_start_);
    return std::nullopt;
  }
  Solved s = future_.get();
  // Its latency is when the loop could have it: at least as late as a wait that found it
  // not ready (the solve's own clock misses the thread's start and the hand-over).
  s.wall_s = std::max(s.wall_s, missed_s_);
  if (s.wall_s > t - rec.t_start + 1e-9) {
    // Finished during the wait but later than this tick: it is used from the next one.
    finished_ = std::move(s);
    return std::nullopt;
  }
  return s;
}

void OnlinePlanner::finish(Solved solved, double t, OnlineTick& tick, std::optional<core::Trajectory>& use) {
  OnlinePlanRecord& rec = plans_.back();
  in_flight_ = false;
  rec.latency_s = solved.wall_s;
  rec.t_available = rec.t_start + solved.wall_s;
  const backends::NlpSummary& sm = solved.result.summary;
  rec.status = core::to_string(sm.status.code);
  rec.iterations = sm.iterations;
  rec.cost = sm.cost;
  rec.c_max = sm.c_max;
  if (!sm.status.ok() || solved.result.trajectory.x.cols() != rec.knots) {
    rec.outcome = "failed";
  } else if (solved.wall_s > timeout()) {
    rec.outcome = "late";
  } else {
    rec.outcome = "used";
    rec.t_used = t;
    current_ = solved.result.trajectory;
    current_id_ = rec.id;
    snapshot_ = pending_snapshot_;
    use = current_;
  }
  tick.event = rec.outcome == "used" ? "used" : rec.outcome == "late" ? "late" : "failed";
}

std::optional<core::Trajectory> OnlinePlanner::update(double t, const Eigen::VectorXd& x, OnlineTick& tick) {
  std::optional<core::Trajectory> use;
  tick = {};
  if (in_flight_) {
    std::optional<Solved> done;
    if (!scenario_.simulation.online.synchronous && finished_) {
      // Finished after the previous tick (threaded): used now.
      done = std::move(finished_);
      finished_.reset();
    } else {
      done = collect(t);
    }
    if (done) finish(std::move(*done), t, tick, use);
  }
  if (!in_flight_) {
    const std::string why = trigger(t, x);
    if (!why.empty()) {
      start(t, x, why);
      if (tick.event[0] == '\0') tick.event = "started";
      // A synchronous plan with no latency is used at once.
      if (scenario_.simulation.online.synchronous && scenario_.simulation.online.latency_s <= 0.0) {
        std::optional<Solved> done = collect(t);
        if (done) finish(std::move(*done), t, tick, use);
      }
    }
  }
  tick.plan = current_id_;
  tick.plan_age_s = current_id_ >= 0 ? t - plans_[static_cast<std::size_t>(current_id_)].t_start : 0.0;
  tick.in_flight = in_flight_;
  return use;
}

}  // namespace ocplab::control
