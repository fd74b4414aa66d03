#include "control/experiment.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>

#include "core/interrupt.hpp"
#include "control/flight.hpp"
#include "control/online_planner.hpp"
#include "core/manifold.hpp"
#include "core/validation.hpp"

namespace ocplab::control {

const Flight& freeflyer_flight();
const Flight& model_flight();

namespace {

using problems::Scenario;
using Clock = std::chrono::steady_clock;
constexpr double kInf = std::numeric_limits<double>::infinity();

/// The reference of a phase starting at t0: the plan (shifted to t0) or the
/// set points (waypoints) sampled on the controller's grid.
core::Trajectory phase_reference(const Scenario& s, const PlanProvider& planner, double t0, double duration,
                                 PhaseInfo& phase, core::Status& status, double& planning_s) {
  core::Trajectory ref;
  if (s.simulation.reference == Scenario::Simulation::Reference::online) {
    // Replaced by the first online plan once the controllers measure the plant (Experiment::fly).
    ref.t = {t0};
    ref.x = s.initial_state;
    return ref;
  }
  if (s.simulation.reference == Scenario::Simulation::Reference::plan) {
    if (!planner) throw core::ValidationError("planner", "no planner given for a plan reference");
    const auto t_plan = Clock::now();
    const backends::OcpResult plan = planner(s);
    planning_s += std::chrono::duration<double>(Clock::now() - t_plan).count();
    phase.plan_status = std::string(core::to_string(plan.summary.status.code));
    if (!plan.summary.status.ok() || plan.trajectory.x.cols() < 2) {
      status = plan.summary.status;
      status.message = "plan of " + s.name + " failed: " + core::describe(plan.summary.status);
      if (status.ok()) status.code = core::StatusCode::internal_error;
      return ref;
    }
    ref = plan.trajectory;
    // A free-time plan carries its duration T as a last state (core/time_scaling.hpp):
    // the controller tracks the model's states, on the plan's own times.
    if (const int nx = s.model.model->nx(); ref.x.rows() > nx) ref.x.conservativeResize(nx, Eigen::NoChange);
    for (double& t : ref.t) t += t0;
    return ref;
  }
  const double ts = s.controller.ts;
  const int n = static_cast<int>(std::ceil(duration / ts)) + s.controller.N + 2;
  const int nx = s.model.model->nx();
  ref.t.resize(static_cast<std::size_t>(n));
  ref.x.resize(nx, n);
  ref.u = Eigen::MatrixXd::Zero(s.model.model->nu(), n);
  Eigen::VectorXd setpoint = s.initial_state;
  for (std::size_t i = 0; i < s.goal_mask.size(); ++i) {
    if (s.goal_mask[i]) setpoint[static_cast<Eigen::Index>(i)] = s.goal_state[static_cast<Eigen::Index>(i)];
  }
  for (int k = 0; k < n; ++k) {
    const double t = k * ts;
    ref.t[static_cast<std::size_t>(k)] = t0 + t;
    const Eigen::VectorXd* x = &setpoint;
    for (const auto& w : s.simulation.waypoints) {
      if (w.t <= t + 1e-9) x = &w.state;
    }
    ref.x.col(k) = *x;
  }
  return ref;
}

double phase_duration(const Scenario& s, const core::Trajectory& ref, double t0) {
  if (s.simulation.duration > 0.0) return s.simulation.duration;
  if (s.simulation.reference == Scenario::Simulation::Reference::plan && !ref.t.empty()) return ref.t.back() - t0;
  // online: the scenario's arrival time, (knots - 1) dt, like its offline plan's.
  return (s.knots - 1) * s.dt;
}

/// A phase's scenario with the perturbation's overrides of its controller.
Scenario phase_scenario(Scenario s, const Perturbation& pert) {
  if (pert.deadline_s) {
    if (!(*pert.deadline_s >= 0.0 && *pert.deadline_s < s.controller.ts)) {
      throw core::ValidationError("perturbation.deadline_s", "must lie in [0, controller.ts)");
    }
    if (s.controller.scheme == "sqp" && *pert.deadline_s > 0.0)
      throw core::ValidationError("perturbation.deadline_s", "controller.scheme sqp has no deadline");
    s.controller.deadline_s = *pert.deadline_s;
  }
  return s;
}

/// One experiment, one controller: a following phase (simulation.then) flies the first
/// phase's control scheme -- controller.scheme, its options, deadline and baseline gains
/// (a sweep's or the command line's choice of scheme reaches every phase).
Scenario inherit_control(Scenario next, const Scenario& first) {
  next.controller.scheme = first.controller.scheme;
  next.controller.options = first.controller.options;
  next.controller.deadline_s = first.controller.deadline_s;
  next.controller.baseline = first.controller.baseline;
  // The vehicles keep their sensors (which replace any noise of the next file).
  if (first.simulation.sensor) {
    next.simulation.sensor = first.simulation.sensor;
    next.simulation.noise_p = next.simulation.noise_v = next.simulation.noise_theta = next.simulation.noise_w = 0.0;
  }
  return next;
}

ClosedLoopOptions loop_options(const Scenario& s, const Perturbation& pert) {
  ClosedLoopOptions o;
  o.ts = s.controller.ts;
  o.deadline_s = s.controller.deadline_s;
  o.faults = pert.faults;
  o.delay = s.simulation.delay;
  o.delay_s = s.simulation.delay_s;
  o.noise = {s.simulation.noise_p, s.simulation.noise_v, s.simulation.noise_theta, s.simulation.noise_w};
  o.seed = s.simulation.seed;
  o.sensor = s.simulation.sensor;
  if (pert.noise && !o.sensor) o.noise = *pert.noise;  // a sensor has its own noise
  if (pert.seed) o.seed = *pert.seed;
  return o;
}

/// The summary of the records; `clearance[i]` is the scenario whose obstacles apply to phase i.
void summarize(ExperimentResult& r, const std::vector<Scenario>& clearance) {
  ExperimentSummary& sm = r.summary;
  std::vector<std::vector<double>> errors, estimate_errors, sample_errors;
  std::vector<double> delay, fb, prep;
  sm.min_obstacle_clearance_m = kInf;
  for (std::size_t i = 0; i < r.records.size();) {
    // One tick: the records of the same time and phase.
    std::size_t j = i;
    while (j < r.records.size() && r.records[j].t == r.records[i].t && r.record_phase[j] == r.record_phase[i]) ++j;
    const Scenario& s = clearance[static_cast<std::size_t>(r.record_phase[i])];
    for (std::size_t k = i; k < j; ++k) {
      const LoopRecord& rec = r.records[k];
      // Each measured point against the barriers of its own model's clearance radius.
      const Eigen::Vector3d p = position_of(*s.model.model, rec.x);
      for (const core::SphereObstacle& o : s.obstacles) {
        // A moving obstacle where it is at the record's time (and only while it exists).
        if (!o.active_at(rec.t)) continue;
        sm.min_obstacle_clearance_m =
            std::min(sm.min_obstacle_clearance_m, (p - o.center_at(rec.t)).norm() - o.barrier_radius());
      }
      const std::vector<std::string>& labels = r.record_labels[static_cast<std::size_t>(r.record_phase[k])];
      for (std::size_t e = 0; e < labels.size(); ++e) {
        auto it = std::find(sm.error_labels.begin(), sm.error_labels.end(), labels[e]);
        if (it == sm.error_labels.end()) {
          sm.error_labels.push_back(labels[e]);
          errors.emplace_back();
          estimate_errors.emplace_back();
          sample_errors.emplace_back();
          it = sm.error_labels.end() - 1;
        }
        const auto label = static_cast<std::size_t>(it - sm.error_labels.begin());
        const auto at = static_cast<Eigen::Index>(e);
        errors[label].push_back(rec.errors[at]);
        if (rec.estimate_errors.size() == 0) continue;
        if (std::isfinite(rec.estimate_errors[at])) estimate_errors[label].push_back(rec.estimate_errors[at]);
        if (std::isfinite(rec.sample_errors[at])) sample_errors[label].push_back(rec.sample_errors[at]);
      }
      if (rec.estimate_errors.size() > 0 && !rec.estimate_errors.allFinite()) ++sm.nonfinite_estimates;
      delay.push_back(rec.delay_s);
      fb.push_back(rec.step.feedback_s);
      prep.push_back(rec.step.preparation_s);
      sm.energy += s.controller.ts * rec.u.squaredNorm();
      if (rec.step.source != backends::rti::ControlSource::optimal) ++sm.non_optimal_steps;
      if (rec.step.source == backends::rti::ControlSource::relaxed) ++sm.relaxed_steps;
      if (!rec.step.fast_path) ++sm.off_fast_path_steps;
      if (rec.overrun) ++sm.overruns;
      sm.max_qp_iterations = std::max(sm.max_qp_iterations, rec.step.qp_iterations);
      sm.max_slack = std::max(sm.max_slack, rec.step.max_slack);
      if (rec.step.max_slack > kSoftActiveSlack) ++sm.soft_active_steps;
    }
    ++sm.steps;
    i = j;
  }
  for (std::vector<double>& e : errors) sm.errors.push_back(stats_of(std::move(e)));
  if (!r.records.empty() && r.records.front().estimate_errors.size() > 0) {
    for (std::vector<double>& e : estimate_errors) sm.estimate_errors.push_back(stats_of(std::move(e)));
    for (std::vector<double>& e : sample_errors) sm.sample_errors.push_back(stats_of(std::move(e)));
  }
  sm.delay = stats_of(delay);
  sm.feedback = stats_of(fb);
  sm.preparation = stats_of(prep);
}

/// One experiment in flight: the plant, the phases flown so far, the records.
class Experiment {
 public:
  Experiment(const Scenario& scenario, const PlanProvider& planner, const ExperimentOptions& options)
      : scenario_(scenario), planner_(planner), options_(options), flight_(flight_for(scenario)) {}

  ExperimentResult run() {
    const auto start = Clock::now();
    std::vector<Scenario> next = flight_.following_phases(scenario_);
    const Perturbation& pert = options_.perturbation;
    const core::Model& model = *scenario_.model.model;
    if (pert.initial_error.size() != 0 && pert.initial_error.size() != model.ndx()) {
      throw core::ValidationError("perturbation.initial_error",
                                  "expected " + std::to_string(model.ndx()) + " entries (the model's tangent space)");
    }
    if (!(pert.payload_scale > 0.0) || !std::isfinite(pert.payload_scale)) {
      throw core::ValidationError("perturbation.payload_scale", "must be positive and finite");
    }
    if (scenario_.simulation.reference == Scenario::Simulation::Reference::online) {
      // Bad online settings are input errors, raised before anything flies.
      if (!next.empty() || flight_.configuration(scenario_) == "pair") {
        throw core::ValidationError(field_of(scenario_, "simulation.reference"),
                                    "online planning flies one phase of one model (not the pair's approach or "
                                    "simulation.then)");
      }
      (void)OnlinePlanner(scenario_);
    }
    plant_ = flight_.make_plant(scenario_, pert);
    // Bad input has been rejected above (ValidationError); from here on a failure
    // ends the run with a status, whatever throws.
    try {
      fly_all(next);
    } catch (const core::ValidationError& e) {
      // A phase's controller rejected its problem (e.g. an OCP the RTI does not support).
      result_.status = {core::StatusCode::invalid_input, core::NanOrigin::none, 0, e.what()};
    } catch (const std::exception& e) {
      result_.status = {core::StatusCode::internal_error, core::NanOrigin::none, 0, e.what()};
    }
    summarize(result_, clearance_);
    result_.plant = plant_->counters();
    result_.summary.shaft_energy_J = plant_->shaft_energy_J();
    result_.wall_time_s = std::chrono::duration<double>(Clock::now() - start).count() - result_.planning_time_s;
    return std::move(result_);
  }

 private:
  void fly_all(const std::vector<Scenario>& next) {
    Phase first;
    first.scenario = phase_scenario(scenario_, options_.perturbation);
    first.configuration = flight_.configuration(scenario_);
    if (!fly(first, flight_.ends_at_event(first, !next.empty()))) return;
    for (std::size_t i = 0; i < next.size(); ++i) {
      Phase phase;
      phase.configuration = flight_.transition(*plant_, result_.grasp);
      phase.scenario = phase_scenario(inherit_control(next[i], scenario_), options_.perturbation);
      phase.t_start = plant_->time();
      // The next phase's plan is the offline one from its file (Sec. 6.6: two problems);
      // the NMPC takes it up from wherever the transition left the system.
      if (!fly(phase, flight_.ends_at_event(phase, i + 1 < next.size()))) return;
      result_.grasp.model_switches = static_cast<int>(phase.controllers.size());
    }
    result_.status = core::Status::Success();
  }

  /// The phase's reference and end time; false (status set) when its plan failed.
  bool prepare_phase(Phase& ph, PhaseInfo& info) {
    core::Status st;
    ph.reference = phase_reference(ph.scenario, planner_, ph.t_start, 0.0, info, st, result_.planning_time_s);
    if (st.ok() && ph.scenario.simulation.reference == Scenario::Simulation::Reference::setpoint) {
      const double d = phase_duration(ph.scenario, ph.reference, ph.t_start);
      ph.reference = phase_reference(ph.scenario, planner_, ph.t_start, d, info, st, result_.planning_time_s);
    }
    info.t_start = ph.t_start;
    clearance_.push_back(flight_.clearance_scenario(ph));
    if (!st.ok()) {
      info.t_end = ph.t_start;
      result_.phases.push_back(info);
      result_.status = st;
      return false;
    }
    ph.t_end = ph.t_start + phase_duration(ph.scenario, ph.reference, ph.t_start);
    return true;
  }

  /// Flies one phase to its end (or, until_event, to the flight's event within the
  /// scenario's grasp timeout after its end).  False when the run must stop.
  bool fly(Phase& ph, bool until_event) {
    const int index = static_cast<int>(result_.phases.size());
    PhaseInfo info;
    info.scenario = ph.scenario.name;
    if (!prepare_phase(ph, info)) return false;
    flight_.make_controllers(ph, *plant_);
    for (const LoopController& c : ph.controllers) info.controllers.push_back(c.name);
    std::unique_ptr<OnlinePlanner> online;
    if (ph.scenario.simulation.reference == Scenario::Simulation::Reference::online) {
      online = std::make_unique<OnlinePlanner>(ph.scenario);
      if (!first_online_plan(ph, info, *online)) return false;
    }
    ClosedLoopOptions lo = loop_options(ph.scenario, options_.perturbation);
    if (options_.after_feedback) {
      const std::size_t offset = result_.records.size();
      lo.after_feedback = [this, offset](std::size_t record, int controller, const MpcStep& step, const MpcController& mpc) {
        options_.after_feedback(offset + record, controller, step, mpc);
      };
    }
    ClosedLoop loop(*plant_, lo);
    loop.bind(ph.controllers, true);
    result_.record_labels.push_back(loop.errors(0).labels());
    const double ts = loop.options().ts;
    const double deadline = until_event ? ph.t_end + ph.scenario.simulation.grasp_timeout : ph.t_end;
    const auto event = [&] { return plant_->time() + 0.5 * ts >= ph.t_end && flight_.event_ready(ph, loop); };
    bool ok = true;
    std::vector<OnlineTick> ticks;
    while (plant_->time() + 0.5 * ts < deadline) {
      ok = tick(loop, ph, deadline);
      if (!ok) break;
      if (online) {
        // The planner sees the state the first controller measures; a plan it finished
        // in time is taken up by every controller for the next feedback.
        // The tick's records used the plan in use before this update (the newest used one).
        const std::vector<OnlinePlanRecord>& plans = online->plans();
        int in_use = -1;
        for (const OnlinePlanRecord& p : plans) in_use = p.outcome == "used" ? p.id : in_use;
        const bool was_in_flight = !plans.empty() && plans.back().outcome.empty();
        const double t_record = loop.records().back().t;
        OnlineTick t;
        const double now = plant_->time();
        std::optional<core::Trajectory> plan = online->update(now, loop.measure(ph.controllers.front()), t);
        t.plan = in_use;
        t.plan_age_s = in_use >= 0 ? t_record - plans[static_cast<std::size_t>(in_use)].t_start : 0.0;
        t.in_flight = was_in_flight;
        if (plan) {
          for (LoopController& c : ph.controllers) {
            c.mpc->set_reference(*plan);
            c.mpc->prepare(now);
          }
          ph.reference = std::move(*plan);
        }
        for (std::size_t c = 0; c < ph.controllers.size(); ++c) ticks.push_back(t);
      }
      if (until_event && event()) break;
    }
    if (online) {
      online->stop();
      record_online(*online, ticks, loop.records().size());
    }
    for (const LoopRecord& r : loop.records()) {
      result_.records.push_back(r);
      result_.record_phase.push_back(index);
    }
    result_.sensing += loop.sensing_counters();
    info.t_end = plant_->time();
    result_.phases.push_back(info);
    if (ok && until_event && !event()) {
      result_.status = {core::StatusCode::no_progress, core::NanOrigin::none, 0,
                        "the vehicles did not reach the pickup pose within " +
                            core::format_number(ph.scenario.simulation.grasp_timeout) + " s of the approach's end"};
      ok = false;
    }
    return ok;
  }

  /// The first plan of an online phase, from the state its first controller measures
  /// (planning time, like an offline plan's); false (status set) when it failed.
  bool first_online_plan(Phase& ph, PhaseInfo& info, OnlinePlanner& online) {
    const LoopController& first = ph.controllers.front();
    const Eigen::VectorXd x0 = plant_->measure(first.measured_body, first.measure_cluster);
    const auto t_plan = Clock::now();
    const backends::OcpResult plan = online.first_plan(ph.t_start, x0);
    result_.planning_time_s += std::chrono::duration<double>(Clock::now() - t_plan).count();
    info.plan_status = std::string(core::to_string(plan.summary.status.code));
    if (!plan.summary.status.ok() || plan.trajectory.x.cols() < 2) {
      result_.status = plan.summary.status;
      result_.status.message = "online plan of " + ph.scenario.name + " failed: " + core::describe(plan.summary.status);
      if (result_.status.ok()) result_.status.code = core::StatusCode::internal_error;
      info.t_end = ph.t_start;
      result_.phases.push_back(info);
      online.stop();
      result_.online_plans = online.plans();
      return false;
    }
    ph.reference = plan.trajectory;
    for (LoopController& c : ph.controllers) c.mpc->set_reference(ph.reference);
    return true;
  }

  /// An online phase's plans and per-record ticks (aligned with the records to come).
  void record_online(const OnlinePlanner& online, const std::vector<OnlineTick>& ticks, std::size_t records) {
    // Records of the phase: the ones before the run, then this phase's (one tick entry
    // per record, the last tick's when the loop stopped on a failure).
    result_.online_ticks.resize(result_.records.size());
    for (std::size_t k = 0; k < records; ++k) {
      result_.online_ticks.push_back(k < ticks.size() ? ticks[k] : OnlineTick{});
    }
    result_.online_plans.insert(result_.online_plans.end(), online.plans().begin(), online.plans().end());
  }

  /// One tick of the loop; false (status set) on a failed step or a non-finite state.
  bool tick(ClosedLoop& loop, const Phase& ph, double t_end) {
    const core::Status s = loop.step();
    if (!s.ok()) {
      result_.status = s;
      return false;
    }
    for (std::size_t k = loop.records().size() - ph.controllers.size(); k < loop.records().size(); ++k) {
      if (!loop.records()[k].x.allFinite()) {
        result_.status = {core::StatusCode::nan_detected, core::NanOrigin::model, 0, "the plant state became non-finite"};
        return false;
      }
    }
    if (options_.progress) options_.progress(plant_->time(), t_end, loop.records().back());
    core::interruption_point();
    return true;
  }

  const Scenario& scenario_;
  const PlanProvider& planner_;
  const ExperimentOptions& options_;
  const Flight& flight_;
  std::unique_ptr<sim::System> plant_;
  ExperimentResult result_;
  std::vector<Scenario> clearance_;  // per phase
};

}  // namespace

MpcOptions mpc_options(const Scenario& s) {
  MpcOptions o;
  set_scheme(o, s.controller.scheme);
  o.baseline.gains = s.controller.baseline;
  if (o.scheme == Scheme::nlp) {
    o.nlp_options = s.controller.options;  // the backend parses them when the controller is built
  } else {
    backends::rti::rti_option_table().set_all(o.rti, s.controller.options, "controller.options");
  }
  o.rti.qp_solver = s.controller.qp_solver;
  o.rti.feedback_deadline_s = s.controller.deadline_s;
  return o;
}

void check_controller_options(const Scenario& s) {
  // This phase and the ones it hands over to (simulation.then), each its own scenario file.
  Scenario phase = s;
  for (int depth = 0; depth < 16; ++depth) {
    try {
      const MpcOptions o = mpc_options(phase);
      if (o.scheme != Scheme::nlp) {
        std::string error;
        if (!o.rti.is_valid(&error)) throw core::ValidationError("controller.options", error);
      } else {
        (void)backends::make_solver(o.nlp_backend, nlp_config(o));
      }
    } catch (const core::ValidationError& e) {
      if (depth == 0) throw;
      // A later phase's file: named, since the command line named the first.
      const std::string what = e.what();
      throw core::ValidationError(phase.file + ": " + e.field(), what.substr(std::min(what.size(), e.field().size() + 2)));
    }
    if (phase.simulation.then.empty()) return;
    phase = load_next_phase(phase);
  }
}

const Flight& flight_for(const Scenario& scenario) {
  return scenario.model_family == "freeflyer" ? freeflyer_flight() : model_flight();
}

std::string field_of(const Scenario& s, const std::string& field) {
  const std::string w = s.where(field);
  return w.ends_with(field) ? w : w + ": " + field;
}

Eigen::VectorXd perturbed_state(const core::Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& e) {
  if (e.size() == 0) return x;
  if (e.size() != model.ndx()) {
    throw core::ValidationError("perturbation.initial_error", "expected " + std::to_string(model.ndx()) + " entries");
  }
  const core::TangentSpace tangent(model);
  Eigen::VectorXd y(x.size());
  tangent.plus(x, e, y);
  core::normalize_quaternions(y, model.quaternion_offsets());
  return y;
}

Stats ExperimentSummary::error(const std::string& label) const {
  const auto it = std::find(error_labels.begin(), error_labels.end(), label);
  return it == error_labels.end() ? Stats{} : errors[static_cast<std::size_t>(it - error_labels.begin())];
}

Stats stats_of(std::vector<double> values) {
  Stats s;
  if (values.empty()) return s;
  double sum = 0.0, sq = 0.0;
  for (double v : values) {
    sum += v;
    sq += v * v;
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  s.rms = std::sqrt(sq / n);
  std::sort(values.begin(), values.end());
  const auto at = [&](double q) {
    const std::size_t k = static_cast<std::size_t>(std::ceil(q * n)) - 1;
    return values[std::min(values.size() - 1, k)];
  };
  s.p50 = at(0.5);
  s.p99 = at(0.99);
  s.max = values.back();
  return s;
}

problems::Scenario load_next_phase(const problems::Scenario& s) {
  namespace fs = std::filesystem;
  std::string name = s.simulation.then;
  if (!s.file.empty()) {
    const fs::path sibling = fs::path(s.file).parent_path() / name;
    std::error_code ec;
    if (fs::is_regular_file(sibling, ec)) name = sibling.string();
    else if (fs::is_regular_file(sibling.string() + ".yaml", ec)) name = sibling.string() + ".yaml";
  }
  try {
    return problems::load_scenario(problems::resolve_scenario(name));
  } catch (const core::ValidationError& e) {
    throw core::ValidationError(field_of(s, "simulation.then"), e.what());
  }
}

ExperimentResult run_experiment(const Scenario& scenario, const PlanProvider& planner,
                                const ExperimentOptions& options) {
  return Experiment(scenario, planner, options).run();
}

}  // namespace ocplab::control
