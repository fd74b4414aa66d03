#pragma once
// An experiment from a scenario file (docs/experiments.md): the plant, the NMPC
// controllers and their references built from the scenario's model, controller
// and simulation sections, flown by the ClosedLoop, summarized.  What is
// particular to a model family (its plant, its cases, its phase changes) is its
// Flight (control/flight.hpp); this half is the same for every family.
//
// Plans come from a PlanProvider (the run command caches them); a failed plan,
// an integration failure or a non-finite state ends the experiment with that
// status, never an exception.
#include <Eigen/Core>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backends/solver.hpp"
#include "problems/scenario.hpp"
#include "control/closed_loop.hpp"
#include "control/online_planner.hpp"

namespace ocplab::control {

/// Plans a scenario's offline problem (returns the solver's result).
using PlanProvider = std::function<backends::OcpResult(const problems::Scenario&)>;

struct PhaseInfo {
  std::string scenario;     // its name
  double t_start = 0.0, t_end = 0.0;
  std::string plan_status;  // "" for set-point references
  std::vector<std::string> controllers;
};

struct GraspEvent {
  double t = -1.0;  // < 0: no grasp
  Eigen::Vector3d linear_momentum_before = Eigen::Vector3d::Zero(), linear_momentum_after = Eigen::Vector3d::Zero();
  Eigen::Vector3d angular_momentum_before = Eigen::Vector3d::Zero(), angular_momentum_after = Eigen::Vector3d::Zero();
  int model_switches = 0;  // controllers re-built for the new model
};

struct Stats {
  double mean = 0.0, p50 = 0.0, p99 = 0.0, max = 0.0, rms = 0.0;
};
Stats stats_of(std::vector<double> values);

struct ExperimentSummary {
  int steps = 0;                      // ticks
  double simulated_s = 0.0;
  /// Tracking errors over every controller and tick, per state-group label
  /// (TrackingErrors: p, v, att, w for the free-flyer), in the first phase's order.
  std::vector<std::string> error_labels;
  std::vector<Stats> errors;
  /// The statistics of one label (zero when no controller's model has it).
  [[nodiscard]] Stats error(const std::string& label) const;
  Stats delay;                        // feedback delay applied [s]
  Stats feedback;                     // measured feedback wall time [s]
  Stats preparation;                  // [s]
  double min_obstacle_clearance_m = 0.0;  // +inf without obstacles
  double energy = 0.0;                // integral of sum_i f_i^2 dt over every applied input [N^2 s] (the effort)
  /// The rotors' shaft energy [J], integrated exactly by the plant (sim::System::shaft_energy_J;
  /// NaN without a power model).
  double shaft_energy_J = std::numeric_limits<double>::quiet_NaN();
  int non_optimal_steps = 0;          // records whose control source was not the QP solution
  int relaxed_steps = 0;              // of which the QP was infeasible and solved relaxed (closed loop)
  /// Records whose control did not come from the active-set sweep (the rti scheme's
  /// interior point fallback, its failures, and every step of the other schemes).
  int off_fast_path_steps = 0;
  int overruns = 0;
  int max_qp_iterations = 0;
  /// Soft constraints (controller.soft): the largest slack any step's QP accepted, and
  /// the steps where one exceeded kSoftActiveSlack (a soft row gave way).
  double max_slack = 0.0;
  int soft_active_steps = 0;
  /// With a sensor (simulation.sensor; else empty): per label of error_labels, the
  /// statistics of the error of the state the controllers got (LoopRecord::estimate_errors)
  /// and of the newest raw sample (sample_errors), over their finite values; and the
  /// records where the state the controller got was not finite.
  std::vector<Stats> estimate_errors, sample_errors;
  int nonfinite_estimates = 0;
};

/// A slack above this counts as a soft row that gave way (the interior point method
/// leaves slacks of the order of its complementarity tolerance on rows that hold).
inline constexpr double kSoftActiveSlack = 1e-6;

struct ExperimentResult {
  core::Status status;  // success, or why the run stopped
  std::vector<PhaseInfo> phases;
  std::vector<LoopRecord> records;
  std::vector<int> record_phase;  // the phase of each record (its controller: phases[...].controllers[record.controller])
  std::vector<std::vector<std::string>> record_labels;  // per phase: the labels of its records' errors
  GraspEvent grasp;
  ExperimentSummary summary;
  double wall_time_s = 0.0;      // the closed loop's wall time (planning excluded)
  double planning_time_s = 0.0;  // spent in the PlanProvider
  sim::PlantCounters plant;           // what the plant's integrator did over the whole run
  /// reference online: every plan made in flight, and per record the plan in use
  /// (aligned with `records`; empty when no phase planned online).
  std::vector<OnlinePlanRecord> online_plans;
  std::vector<OnlineTick> online_ticks;
  /// What the sensors did over every phase (zero without a sensor).
  SensingCounters sensing;
};

/// Departures of the simulated world from the scenario (`ocplab montecarlo`).
struct Perturbation {
  /// The plant's start moved by this tangent vector (the model's ndx: its groups in
  /// order, a quaternion as a body rotation vector; free-flyer dp, dv, dtheta, dw); empty = none.
  Eigen::VectorXd initial_error;
  double payload_scale = 1.0;        // mass and inertia of every payload body of the plant (free-flyer)
  Eigen::Vector3d force = Eigen::Vector3d::Zero();   // constant disturbance on the first vehicle [N], world axes (free-flyer)
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();  // [N m], world axes (free-flyer)
  /// A constant bias on every input (nu, model units) of the generic plant; empty = none.
  Eigen::VectorXd input_bias;
  std::optional<MeasurementNoise> noise;             // replaces the scenario's noise (ignored with a sensor)
  std::optional<unsigned long long> seed;            // replaces the scenario's seed
  std::optional<double> deadline_s;                  // replaces every phase's controller.deadline_s
  std::vector<Fault> faults;
};

struct ExperimentOptions {
  /// Called after every tick (progress display); may be empty.
  std::function<void(double t, double t_end, const LoopRecord& last)> progress{};
  Perturbation perturbation{};
  /// ClosedLoopOptions::after_feedback of every phase (the record index counts over the whole run).
  std::function<void(std::size_t record, int controller, const MpcStep& step, const MpcController& mpc)>
      after_feedback{};
};

/// Runs the experiment of `scenario` (validated: errors name the field).
ExperimentResult run_experiment(const problems::Scenario& scenario, const PlanProvider& planner,
                                const ExperimentOptions& options = {});

/// The `then` scenario of a phase, resolved next to the scenario's own file.
problems::Scenario load_next_phase(const problems::Scenario& scenario);

}  // namespace ocplab::control
