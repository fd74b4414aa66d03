#pragma once
// How a model family flies in closed loop (the experiment's family-specific half):
// its plant, the controllers of a phase bound to that plant, what follows a
// phase, and where Monte Carlo's stuck-input fault acts.  run_experiment
// (control/experiment.hpp) is the generic half: references, phases, the loop,
// the summary.
//
// Two flights exist: the free-flyer's (control/freeflyer_flight.cpp: the
// high-fidelity rigid-cluster plant, single/payload/formation/pair cases, the
// unmodelled payload, the formation's grasp between approach and transport) and
// the generic one of every other family (control/model_flight.cpp: the family's
// own dynamics on the generic CVODE plant, one controller).  flight_for() picks
// by the scenario's model family.
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "control/closed_loop.hpp"
#include "control/experiment.hpp"
#include "control/mpc_controller.hpp"
#include "problems/scenario.hpp"
#include "sim/system.hpp"

namespace ocplab::control {

/// One phase of an experiment: its scenario, controllers and reference.
struct Phase {
  problems::Scenario scenario;
  std::string configuration;  // the family's name for the phase's case ("single", "pair", ...; "" generic)
  std::vector<std::unique_ptr<MpcController>> mpcs;
  std::vector<LoopController> controllers;
  core::Trajectory reference;
  double t_start = 0.0, t_end = 0.0;
};

/// Where the stuck-input fault of a Monte Carlo run acts: an actuator and its input count.
struct FaultTarget {
  std::string actuator;
  int inputs = 0;
};

class Flight {
 public:
  virtual ~Flight() = default;
  /// Checks what the family can fly of the scenario (throws ValidationError naming
  /// the field) and returns the phases after the first (loaded and checked).
  [[nodiscard]] virtual std::vector<problems::Scenario> following_phases(const problems::Scenario& s) const = 0;
  /// The first phase's case name (Phase::configuration).
  [[nodiscard]] virtual std::string configuration(const problems::Scenario& s) const = 0;
  /// The plant at the scenario's initial state, moved and loaded by the perturbation.
  [[nodiscard]] virtual std::unique_ptr<sim::System> make_plant(const problems::Scenario& s,
                                                                const Perturbation& perturbation) const = 0;
  /// Builds the controllers of the phase (ph.mpcs, ph.controllers) tracking ph.reference.
  virtual void make_controllers(Phase& ph, const sim::System& plant) const = 0;
  /// The scenario whose obstacles and clearance radius apply to what the phase's controllers measure.
  [[nodiscard]] virtual problems::Scenario clearance_scenario(const Phase& ph) const { return ph.scenario; }
  /// Whether the phase ends at an event (the grasp) rather than at its end time.
  [[nodiscard]] virtual bool ends_at_event(const Phase& /*ph*/, bool has_next) const { return has_next; }
  /// The event of the phase has happened (checked after every tick past the phase's end).
  [[nodiscard]] virtual bool event_ready(const Phase& /*ph*/, const ClosedLoop& /*loop*/) const { return true; }
  /// Between a phase and the next (the grasp); the next phase's configuration.
  virtual std::string transition(sim::System& /*plant*/, GraspEvent& /*event*/) const { return ""; }
  /// The actuator a stuck-input fault disables, and its input count.
  [[nodiscard]] virtual FaultTarget fault_target(const problems::Scenario& s) const = 0;
};

/// The flight of the scenario's model family (the free-flyer's, else the generic one).
const Flight& flight_for(const problems::Scenario& scenario);

/// The MPC options of a scenario's controller section.
MpcOptions mpc_options(const problems::Scenario& s);
/// Throws the ValidationError a controller of `s` would (controller.options.<key>,
/// controller.scheme): the commands call it before planning or flying anything.
void check_controller_options(const problems::Scenario& s);
/// x (+) e for a tangent vector e (ndx: the model's groups in order, quaternions as
/// rotation vectors, body side); e empty: x.  Throws ValidationError on a size mismatch.
Eigen::VectorXd perturbed_state(const core::Model& model, const Eigen::VectorXd& x, const Eigen::VectorXd& e);
/// "<file>:<line>: <field>" where the scenario recorded it, else its closest parent followed by the field.
std::string field_of(const problems::Scenario& s, const std::string& field);

}  // namespace ocplab::control
