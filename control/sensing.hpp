#pragma once
// Sensing and estimation in the closed loop (simulation.sensor; docs/design.md
// "Sensing and estimation").  Per controller, a SensingChannel
//
//   - samples the true state of the controller's point at the sensor's rate
//     (OdometrySensor: y = x (+) (b + n), n white, b a random walk, per state group),
//   - holds each sample back for the sensor's delay,
//   - and turns the samples available at a tick into the state the controller's
//     feedback gets: the newest sample (estimator none) or the estimate of a
//     ManifoldEkf (estimator ekf) predicted forward to the tick with the commands the
//     controller applied.
//
// Everything is sized at construction: sampling, filtering and estimating never
// allocate.  States are addressed by the model's groups (labels p, v, att, w of
// control/tracking.hpp), so every model family is sensed the same way.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <optional>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "core/manifold.hpp"
#include "core/model.hpp"
#include "integrators/rk4.hpp"
#include "problems/sensor_settings.hpp"

namespace ocplab::control {

/// One value per tangent direction of the model (ndx): value(label) of the group the
/// direction belongs to, labels as TrackingErrors names them (p, v, att, w, ...).
Eigen::VectorXd per_tangent_direction(const core::Model& model,
                                      const std::function<double(const std::string& label)>& value);

/// The tangent directions (ndx indices) of the model's angle groups: their differences wrap.
std::vector<int> angle_directions(const core::Model& model);

/// An odometry sensor on one model's state (RotorS's odometry plugin in spirit: white
/// Gaussian noise per sample on position, attitude, velocity and body rate) with a bias
/// random walk per component.
class OdometrySensor {
 public:
  OdometrySensor(const core::Model& model, const problems::SensorSettings& settings, std::uint64_t seed);

  /// The sample of the true state x (nx) at time t: the bias walks by N(0, walk^2 (t - t_prev))
  /// from the previous sample (zero before the first), then out = x (+) (b + n) with
  /// n ~ N(0, sigma^2), quaternions renormalized.  Samples must come in time order.
  void sample(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out);

  [[nodiscard]] const Eigen::VectorXd& bias() const { return bias_; }    // ndx, now
  [[nodiscard]] const Eigen::VectorXd& sigma() const { return sigma_; }  // ndx, white noise std
  [[nodiscard]] const Eigen::VectorXd& walk() const { return walk_; }    // ndx, bias random walk density

 private:
  core::TangentSpace tangent_;
  std::vector<int> quaternions_;
  Eigen::VectorXd sigma_, walk_, bias_, dx_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double t_last_ = 0.0;
  bool started_ = false;
};

/// An extended Kalman filter on the state manifold (error state on the tangent space,
/// quaternions composed as core::TangentSpace does) over a model's RK4 discretization:
///   predict:  x+ = Phi(x, u; p, h),  F = E(x+)^+ (dPhi/dx) E(x),  P+ = F P F' + diag(q^2) h
///   update:   z = y (-) x (angles wrapped),  S = P + R,  K = P S^-1,  x = x (+) K z,
///             P = (I - K) P (I - K)' + K R K' (Joseph form, then symmetrized)
/// for a measurement y of the whole state (H = I on the tangent space, R = diag(r^2)).
/// q and r are floored at kMinSigma so that P and S stay positive definite.
class ManifoldEkf {
 public:
  static constexpr double kMinSigma = 1e-6;
  static constexpr double kMaxStep = 0.01;  // [s] longest RK4 step of a prediction

  /// q: process noise densities (ndx, per sqrt(s)); r: measurement noise std (ndx).
  /// The model must outlive the filter.
  ManifoldEkf(const core::Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& r);

  /// x, P = diag(sigma0^2) (floored at kMinSigma).
  void reset(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& sigma0);
  /// Predicts by h >= 0 with input u (nu) held, in steps of at most kMaxStep.
  void predict(const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p, double h);
  /// Fuses a measurement of the whole state.  False (nothing changed) when y is not
  /// finite, or when the update would leave the state or P non-finite.
  bool update(const Eigen::Ref<const Eigen::VectorXd>& y);
  /// out = the state x predicted by h with input u held, covariance untouched (x and
  /// out may be the same vector).
  void propagate(Eigen::Ref<Eigen::VectorXd> x, const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p,
                 double h);

  [[nodiscard]] const Eigen::VectorXd& state() const { return x_; }
  [[nodiscard]] const Eigen::MatrixXd& covariance() const { return P_; }
  [[nodiscard]] const core::TangentSpace& tangent() const { return tangent_; }

 private:
  integrators::Rk4 rk4_;
  core::TangentSpace tangent_;
  std::vector<int> quaternions_;
  std::vector<int> angles_;
  int nx_, ndx_;
  Eigen::VectorXd q2_, r2_;
  Eigen::VectorXd x_, x_next_, z_, dx_, x_saved_;
  Eigen::MatrixXd P_, P_saved_, A_, B_, AE_, F_, S_, Kt_, IK_, tmp_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
};

struct SensingCounters {
  long samples = 0;   // samples taken
  long fused = 0;     // samples the filter fused (estimator ekf) or handed on (none)
  long rejected = 0;  // non-finite samples the filter skipped (estimator ekf)
  SensingCounters& operator+=(const SensingCounters& o) {
    samples += o.samples;
    fused += o.fused;
    rejected += o.rejected;
    return *this;
  }
};

/// One controller's sensor, delay line and estimator.
class SensingChannel {
 public:
  /// The model (the controller's) must outlive the channel; ts sizes the buffers.
  SensingChannel(const core::Model& model, const problems::SensorSettings& settings, std::uint64_t seed, double ts);

  /// Samples the true state x at time t (in time order); `corrupt`: the sample's first
  /// component becomes NaN (the loop's nan_measurement fault).
  void observe(double t, const Eigen::Ref<const Eigen::VectorXd>& x, bool corrupt);
  /// The controller's input vector (its model's nu) in effect from time t on (in time order).
  void command(double t, const Eigen::Ref<const Eigen::VectorXd>& u);
  /// The state the controller's feedback at time t gets (every sample that reached it by
  /// t is processed first): the estimate predicted to t, or the newest sample.  With no
  /// usable sample yet: the newest sample, or before any has come out of the delay line
  /// the first one taken (the start is known).  p: the model's parameters.
  void estimate(double t, std::span<const double> p, Eigen::Ref<Eigen::VectorXd> out);

  /// The newest sample that reached the controller (NaN before any).
  [[nodiscard]] const Eigen::VectorXd& newest_sample() const { return newest_; }
  [[nodiscard]] const SensingCounters& counters() const { return counters_; }
  [[nodiscard]] const ManifoldEkf* filter() const { return ekf_ ? &*ekf_ : nullptr; }
  [[nodiscard]] const OdometrySensor& sensor() const { return sensor_; }

 private:
  /// Runs the filter (state and covariance) from t_filter_ to t with the recorded inputs.
  void filter_to(double t, std::span<const double> p);
  /// The slot of the input in effect at time t (-1 without any input yet).
  [[nodiscard]] int input_at(double t) const;
  /// step(u, h) over [from, to] split where the recorded input changes.
  template <class Step>
  void over_inputs(double from, double to, const Step& step) const;

  problems::SensorSettings settings_;
  OdometrySensor sensor_;
  std::optional<ManifoldEkf> ekf_;
  bool initialized_ = false;
  bool arrived_ = false;  // a sample has come out of the delay line
  double t_filter_ = 0.0;
  // Samples not yet available (a ring: times and states).
  std::vector<double> pending_t_;
  Eigen::MatrixXd pending_;
  int pending_head_ = 0, pending_count_ = 0;
  // Inputs in effect from their times on (a ring, oldest first).
  std::vector<double> input_t_;
  Eigen::MatrixXd inputs_;
  int input_head_ = 0, input_count_ = 0;
  Eigen::VectorXd newest_, sample_, zero_u_;
  SensingCounters counters_;
};

}  // namespace ocplab::control
