#pragma once
// The closed loop (DESIGN.md "Closed loop"): NMPC controllers flying a simulated
// system (sim::System: the free-flyer's CVODE plant, or the generic CVODE plant
// of any model family) at a fixed control period ts.  Every tick t_k = k ts
//
//   1. measures each controller's state from the plant (ground truth, plus
//      optional Gaussian noise), or, with a sensor (ClosedLoopOptions::sensor,
//      control/sensing.hpp), hands it the state its SensingChannel makes of the
//      samples taken at the sensor's rate while the plant flew (the newest, or an
//      EKF's estimate); records keep the true state,
//   2. runs each controller's feedback (MpcController::feedback, timed),
//   3. advances the plant by the feedback delay with the previous commands held,
//      applies the new commands, and advances the rest of the period: the
//      thesis's "double source of error" (Sec. 6.6.2).  The delay is the measured
//      wall time of the feedback (default), a constant, or zero;
//   4. shifts and prepares each controller for the next tick (not on the clock:
//      the preparation runs while the plant flies, as in the RTI scheme).
//
// A controller measures one point of the system: for the free-flyer a body, as
// the CoM state of the body's cluster (its model is that cluster, e.g. the
// payload configuration) or the body's own CoM state (a single-vehicle model,
// also when the plant carries an unmodelled payload).  It drives one or more
// actuators with a contiguous slice of its inputs (model units; the free-flyer's
// plant turns rotor forces into rpm): a distributed formation controller solves
// for 12 inputs and applies its own 6.
//
// The loop addresses states by the model's state groups only (tracking errors,
// measurement noise, the predicted positions of group "p"), never by index, so
// every model family flies through it.
//
// Inputs are checked when bound (errors name the field); step() never throws
// for a numerical failure: a plant integration failure comes back as a Status
// and leaves the plant where it was.
#include <Eigen/Core>
#include <functional>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "control/mpc_controller.hpp"
#include "control/sensing.hpp"
#include "control/tracking.hpp"
#include "core/manifold.hpp"
#include "core/status.hpp"
#include "problems/delay_mode.hpp"
#include "sim/system.hpp"

namespace ocplab::control {

using problems::DelayMode;  // one enum for the scenario and the loop
const char* to_string(DelayMode mode);

/// Standard deviations of the measurement noise, per state group (by its
/// TrackingErrors label): p [m] on group p, v [m/s] on group v, theta [rad] on the
/// orientation group "att" (a rotation vector composed with q, body side; added to
/// an angle), w [rad/s] on group w.  Groups a model lacks are skipped.
struct MeasurementNoise {
  double p = 0.0;
  double v = 0.0;
  double theta = 0.0;
  double w = 0.0;
  [[nodiscard]] bool any() const { return p > 0.0 || v > 0.0 || theta > 0.0 || w > 0.0; }
  /// The standard deviation of the group of that label (0 for any other).
  [[nodiscard]] double of(const std::string& label) const;
};

/// A fault injected into the loop while ticks t_start <= t < t_end (issue 8):
///   nan_measurement     the controller's measurement has a NaN (p_x);
///   rotor_stuck         an input of an actuator (a rotor of a free-flyer vehicle)
///                       gets command 0;
///   qp_failure          the controller's QP solve fails;
///   deadline_overrun    the controller's computer stalls for stall_s before its
///                       feedback completes (with a deadline: timeout, shifted previous;
///                       without: the command arrives late, possibly after the tick);
///   integrator_failure  the plant integration of the tick's first interval fails
///                       (the loop retries it in four restarted sub-steps).
struct Fault {
  enum class Kind { nan_measurement, rotor_stuck, qp_failure, deadline_overrun, integrator_failure };
  Kind kind = Kind::nan_measurement;
  double t_start = 0.0, t_end = 0.0;
  int controller = -1;  // the controller affected (-1: every one)
  std::string vehicle;  // rotor_stuck: the actuator (a free-flyer vehicle)
  int rotor = 0;        // rotor_stuck: its input, 0-based
  double stall_s = 0.0;  // deadline_overrun
  [[nodiscard]] bool active(double t) const { return t + 1e-9 >= t_start && t + 1e-9 < t_end; }
};
const char* to_string(Fault::Kind kind);

struct ClosedLoopOptions {
  double ts = 0.1;  // control period [s]
  DelayMode delay = DelayMode::measured;
  double delay_s = 0.0;  // DelayMode::constant, in [0, ts)
  /// The controllers' feedback deadline [s] (0 = none; as RtiOptions::feedback_deadline_s):
  /// a step whose (stalled) feedback passes it issues its fallback command at the deadline.
  double deadline_s = 0.0;
  MeasurementNoise noise{};
  unsigned long long seed = 1;  // of the noise and of the sensor
  /// A sensor per controller (exclusive with `noise`): samples from the loop's start at
  /// sensor->rate_hz; each controller's channel seeded from (seed, its index).
  std::optional<problems::SensorSettings> sensor{};
  std::vector<Fault> faults{};
  /// Called right after each controller's feedback, with the record's index, the
  /// controller's index and the controller (its QP as solved: `ocplab run --dump-qp`).
  std::function<void(std::size_t record, int controller, const MpcStep& step, const MpcController& mpc)>
      after_feedback{};
  /// Throws core::ValidationError naming the field.
  void validate() const;
};

/// A controller of the loop (the MpcController is owned elsewhere).
struct LoopController {
  std::string name;
  MpcController* mpc = nullptr;
  std::string measured_body;        // the system's point it measures (a free-flyer body)
  bool measure_cluster = true;      // the point's rigid whole (its cluster's CoM state), else the point's own
  std::vector<std::string> driven;  // actuators it commands (free-flyer vehicles)
  int input_offset = 0;             // its first applied input (the driven actuators' inputs follow)
};

/// One controller at one tick.
struct LoopRecord {
  double t = 0.0;
  int controller = 0;
  Eigen::VectorXd x;      // true state of the measured point (the model's nx)
  Eigen::VectorXd x_ref;  // the reference at t (the NMPC's stage 0)
  Eigen::VectorXd u;      // the applied slice of its inputs, model units (clamped by the plant if beyond its limits)
  double delay_s = 0.0;   // from t until the new command took effect
  bool overrun = false;   // the measured feedback took longer than ts (command applied at t + ts)
  MpcStep step;
  Eigen::VectorXd errors;  // per state group (TrackingErrors::labels of the controller's model; eqs. 6.8-6.11)
  double e_p = 0.0;        // the error of group "p" (0 without one)
  double e_att = 0.0;      // the orientation error ("att": ||Delta Theta||, or |d yaw|; 0 without one)
  Eigen::Matrix3Xd prediction;  // the predicted positions (group p, zero-padded to 3-D) of the NMPC solution
  const char* fault = "";  // the fault active for this controller at this tick ("" = none)
  int integrator_retries = 0;  // plant intervals of this tick integrated again after a failure
  /// With a sensor (else empty), per state group as `errors`: the error of the state the
  /// controller's feedback got (the estimate, or the newest sample) against the true x, and
  /// of the newest sample that reached it (NaN entries while it is NaN).
  Eigen::VectorXd estimate_errors, sample_errors;
};

class ClosedLoop {
 public:
  ClosedLoop(sim::System& plant, const ClosedLoopOptions& options);

  /// Binds the controllers (checks bodies, vehicles and input slices against the
  /// plant) and prepares them at the current plant time.  With `initialize`
  /// each controller's guess is built from its measured state (first phase);
  /// without, the controllers keep their guesses (e.g. after a model switch
  /// that already re-initialized them).
  void bind(std::vector<LoopController> controllers, bool initialize = true);

  /// One control period.  Appends one record per controller.
  core::Status step();
  /// Ticks until the plant time reaches t_end (within ts/2) or a tick fails.
  core::Status run_until(double t_end);

  [[nodiscard]] double time() const { return plant_.time(); }
  [[nodiscard]] const std::vector<LoopRecord>& records() const { return records_; }
  [[nodiscard]] const std::vector<LoopController>& controllers() const { return controllers_; }
  [[nodiscard]] const ClosedLoopOptions& options() const { return options_; }
  [[nodiscard]] int ticks() const { return ticks_; }

  /// The (noise-free) state a controller measures now.
  [[nodiscard]] Eigen::VectorXd measure(const LoopController& c) const;
  /// The tracking-error labels of controller c's model (LoopRecord::errors).
  [[nodiscard]] const TrackingErrors& errors(std::size_t c) const { return bindings_[c].errors; }
  /// Controller c's sensing channel (nullptr without a sensor).
  [[nodiscard]] const SensingChannel* sensing(std::size_t c) const { return bindings_[c].sensing.get(); }
  /// The sensing counters summed over the controllers (zero without a sensor).
  [[nodiscard]] SensingCounters sensing_counters() const;

 private:
  struct Binding {
    std::vector<int> inputs;  // per driven actuator
    Eigen::VectorXd u;        // the controller's full input vector
    Eigen::VectorXd applied;  // scratch: one actuator's inputs
    TrackingErrors errors;
    core::TangentSpace tangent{0, {}};
    std::vector<int> quaternions;
    Eigen::VectorXd noise;    // scratch (ndx)
    core::StateGroup position;  // group "p" (size 0 without one)
    std::unique_ptr<SensingChannel> sensing;  // with a sensor
    Eigen::VectorXd fed;        // scratch (nx): the state the feedback gets
  };
  void apply(std::size_t c, double t);
  void add_noise(std::size_t c, Eigen::VectorXd& x);
  /// hold > dt: the end is a sensor sample inside a stretch whose commands hold for `hold`
  /// (System::advance_to_output).
  core::Status advance(double dt, bool fail_first, int& retries, double hold = 0.0);
  /// The time of sensor sample k of the loop.
  [[nodiscard]] double sample_time(long k) const { return sample_t0_ + static_cast<double>(k) / options_.sensor->rate_hz; }
  /// Every controller's channel samples the plant now (the sample's time).
  void sample_all();

  sim::System& plant_;
  ClosedLoopOptions options_;
  std::vector<LoopController> controllers_;
  std::vector<Binding> bindings_;
  std::vector<LoopRecord> records_;
  std::mt19937_64 rng_;
  int ticks_ = 0;
  double sample_t0_ = 0.0;  // the first sample's time (the plant's at bind)
  long next_sample_ = 0;    // the index of the next sample to take
};

}  // namespace ocplab::control
