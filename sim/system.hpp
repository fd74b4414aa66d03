#pragma once
// What a closed loop flies: a simulated system, measured at named points and
// driven through named actuators, both in the units of the prediction model
// (states as the model lays them out, inputs in its input units: rotor forces
// [N] for the free-flyer, whatever a family declares for its own).
//
// Two implementations: the free-flyer's high-fidelity `Plant` (rigid clusters,
// rotor aerodynamics, motor lag, attach/detach; points are bodies, actuators are
// vehicles) and the generic `ModelPlant` (CVODE on any model family's own
// dynamics; one point and one actuator, "system").  control/ builds either from
// a scenario and never looks inside.
#include <Eigen/Core>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "core/status.hpp"
#include "integrators/cvode.hpp"

namespace ocplab::sim {

/// What the integrator did since the plant was built (every advance()).
struct PlantCounters {
  long advances = 0;              // advance() calls with dt > 0
  long restarts = 0;              // CVODE restarts (a command change, a renormalization, a topology change,
                                  // a lag switch)
  long lag_switches = 0;          // reversing rotors passing zero speed (tau_down -> tau_up; a CVODE root)
  long steps = 0;                 // internal steps
  long rhs_evals = 0;
  long jacobian_evals = 0;
  long error_test_fails = 0;
  long nonlinear_conv_fails = 0;
  long failures = 0;              // advance() calls that failed

  /// Adds what a CVODE instance did since `counted` (its stats at the last count) and
  /// moves `counted` to `now`.
  void add(const integrators::CvodeStats& now, integrators::CvodeStats& counted) {
    steps += now.steps - counted.steps;
    rhs_evals += now.rhs_evals - counted.rhs_evals;
    jacobian_evals += now.jacobian_evals - counted.jacobian_evals;
    error_test_fails += now.error_test_fails - counted.error_test_fails;
    nonlinear_conv_fails += now.nonlinear_conv_fails - counted.nonlinear_conv_fails;
    counted = now;
  }
};

class System {
 public:
  virtual ~System() = default;

  [[nodiscard]] virtual double time() const = 0;
  /// Integrates by dt >= 0 [s] with the commands held.  On failure the state and
  /// the time stay as before, and the status says why (never an exception).
  virtual core::Status advance(double dt) = 0;
  /// advance(dt) to an output point inside a longer stretch of held commands (a sensor
  /// sample, control/sensing.hpp): the integrator keeps its history -- no quaternion
  /// renormalization, hence no CVODE restart -- and the next advance continues it.  A
  /// state measured there may have quaternions off unit norm by the integration error.
  /// hold >= dt: the inputs stay as they are for hold from now, so the integrator may step
  /// past the output point and interpolate there (default: an ordinary advance).
  virtual core::Status advance_to_output(double dt, double /*hold*/) { return advance(dt); }

  /// The points a controller can measure.
  [[nodiscard]] virtual std::vector<std::string> points() const = 0;
  /// The state of a point in its model's layout: with `whole`, the state of the
  /// rigid whole the point belongs to (a free-flyer body's cluster CoM), else the
  /// point's own.  Throws core::ValidationError for an unknown point.
  [[nodiscard]] virtual Eigen::VectorXd measure(const std::string& point, bool whole) const = 0;

  /// The actuators a controller can command, and how many inputs each takes.
  [[nodiscard]] virtual std::vector<std::string> actuators() const = 0;
  [[nodiscard]] virtual int actuator_inputs(const std::string& actuator) const = 0;
  /// Commands an actuator (actuator_inputs values, model units); held until the next
  /// call.  Values beyond the actuator's limits are clamped by the plant.
  virtual void apply(const std::string& actuator, std::span<const double> u) = 0;

  [[nodiscard]] virtual PlantCounters counters() const = 0;

  /// The actuators' shaft energy since the system was built [J], integrated exactly
  /// by the system (the free-flyer's rotors: Plant::shaft_energy_J); NaN for a system
  /// without a power model (the generic plant).
  [[nodiscard]] virtual double shaft_energy_J() const { return std::numeric_limits<double>::quiet_NaN(); }
};

}  // namespace ocplab::sim
