#pragma once
// simulation.sensor (docs/scenarios.md, docs/design.md "Sensing and estimation"): what
// each controller's sensor measures of the true state, at which rate and latency, and
// whether a filter estimates the state from it.  The closed loop (control/sensing.hpp)
// flies it; the scenario reads and checks it.
//
// Per state group, by its tracking label (control/tracking.hpp): p [m], v [m/s],
// theta on the orientation group "att" (a rotation vector composed with q on the body
// side, or added to an angle) [rad], w [rad/s].  Groups of other labels are measured
// exactly.
#include <string>

namespace ocplab::problems {

struct SensorSettings {
  enum class Model {
    ideal,     // the exact state, at the sensor's rate and delay (every noise 0 by default)
    odometry,  // RotorS-odometry-like defaults (odometry_preset())
  };
  enum class Estimator {
    none,  // the controller gets the newest sample available (zero-order hold)
    ekf,   // an extended Kalman filter on the state manifold (control/sensing.hpp)
  };
  Model model = Model::ideal;
  double rate_hz = 100.0;  // samples per second, in (0, 10000]
  double delay_s = 0.0;    // a sample of time t reaches the controller at t + delay_s, [0, 1]
  /// White noise, standard deviation per sample and component.
  double noise_p = 0.0, noise_v = 0.0, noise_theta = 0.0, noise_w = 0.0;
  /// Bias random walks: the bias moves by N(0, walk^2 dt) per component between
  /// samples dt apart (a density per sqrt(s)); it starts at zero.
  double bias_walk_p = 0.0, bias_walk_v = 0.0, bias_walk_theta = 0.0, bias_walk_w = 0.0;
  Estimator estimator = Estimator::none;
  /// The EKF's process noise: white-noise densities per sqrt(s) driving each group of
  /// its model's prediction (Q = diag(q^2) dt).
  double ekf_q_p = 1e-3, ekf_q_v = 2e-2, ekf_q_theta = 1e-3, ekf_q_w = 2e-2;
};

/// The odometry preset (docs/design.md cites the sources): RotorS's generic odometry
/// sensor with noise (mav_generic_odometry_sensor.gazebo: 0.01 m, 0.017 rad, 0.01 m/s)
/// at the 100 Hz of its worlds' 0.01 s physics step, no delay; a body-rate noise and bias
/// walk of its ADIS16448 IMU model (gyroscope noise density 3.39e-4 rad/s/sqrt(Hz) at
/// 100 Hz: 3.4e-3 rad/s; bias random walk 3.88e-5 rad/s/sqrt(s)); position and attitude
/// drifts (1e-3 m/sqrt(s), 1e-4 rad/sqrt(s)) of our choosing (RotorS's odometry has
/// none); the EKF.
inline SensorSettings odometry_preset() {
  SensorSettings s;
  s.model = SensorSettings::Model::odometry;
  s.rate_hz = 100.0;
  s.delay_s = 0.0;
  s.noise_p = 0.01;
  s.noise_v = 0.01;
  s.noise_theta = 0.017;
  s.noise_w = 3.4e-3;
  s.bias_walk_p = 1e-3;
  s.bias_walk_v = 0.0;
  s.bias_walk_theta = 1e-4;
  s.bias_walk_w = 3.88e-5;
  s.estimator = SensorSettings::Estimator::ekf;
  return s;
}

}  // namespace ocplab::problems
