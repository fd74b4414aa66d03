#include "control/sensing.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "control/tracking.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kTimeTolerance = 1e-9;  // [s] sample and command times closer than this coincide

/// The first tangent direction of group g: a quaternion before it takes one direction less.
int first_direction(const core::Model& model, const core::StateGroup& g) {
  int quaternions_before = 0;
  for (int q : model.quaternion_offsets()) quaternions_before += q < g.offset ? 1 : 0;
  return g.offset - quaternions_before;
}

/// The sensor's per-group values by label.
double by_label(const std::string& label, double p, double v, double theta, double w) {
  if (label == "p") return p;
  if (label == "v") return v;
  if (label == kAttitudeLabel) return theta;
  if (label == "w") return w;
  return 0.0;
}

/// The slot for a new last entry of a ring of `cap` slots (head: the oldest, count: in use);
/// a full ring drops its oldest entry.
int push_slot(int& head, int& count, int cap) {
  if (count == cap) {
    head = (head + 1) % cap;
    --count;
  }
  return (head + count++) % cap;
}

}  // namespace

Eigen::VectorXd per_tangent_direction(const core::Model& model,
                                      const std::function<double(const std::string& label)>& value) {
  Eigen::VectorXd out = Eigen::VectorXd::Zero(model.ndx());
  const TrackingErrors errors(model);
  for (int i = 0; i < errors.size(); ++i) {
    const core::StateGroup& g = errors.group(i);
    const int size = g.kind == core::GroupKind::quaternion ? 3 : g.size;
    out.segment(first_direction(model, g), size).setConstant(value(errors.labels()[static_cast<std::size_t>(i)]));
  }
  return out;
}

std::vector<int> angle_directions(const core::Model& model) {
  std::vector<int> out;
  for (const core::StateGroup& g : model.state_groups()) {
    if (g.kind != core::GroupKind::angle) continue;
    for (int k = 0; k < g.size; ++k) out.push_back(first_direction(model, g) + k);
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// OdometrySensor

OdometrySensor::OdometrySensor(const core::Model& model, const problems::SensorSettings& s, std::uint64_t seed)
    : tangent_(model), quaternions_(model.quaternion_offsets()), rng_(seed) {
  sigma_ = per_tangent_direction(
      model, [&](const std::string& l) { return by_label(l, s.noise_p, s.noise_v, s.noise_theta, s.noise_w); });
  walk_ = per_tangent_direction(model, [&](const std::string& l) {
    return by_label(l, s.bias_walk_p, s.bias_walk_v, s.bias_walk_theta, s.bias_walk_w);
  });
  bias_ = Eigen::VectorXd::Zero(model.ndx());
  dx_ = Eigen::VectorXd::Zero(model.ndx());
}

void OdometrySensor::sample(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> out) {
  const double dt = started_ ? std::max(0.0, t - t_last_) : 0.0;
  started_ = true;
  t_last_ = t;
  const double root = std::sqrt(dt);
  // One draw per direction with a nonzero walk, then per direction with nonzero noise.
  for (Eigen::Index i = 0; i < bias_.size(); ++i) {
    if (walk_[i] > 0.0 && root > 0.0) bias_[i] += walk_[i] * root * normal_(rng_);
  }
  for (Eigen::Index i = 0; i < dx_.size(); ++i) dx_[i] = bias_[i] + (sigma_[i] > 0.0 ? sigma_[i] * normal_(rng_) : 0.0);
  out = x;
  core::normalize_quaternions(out, quaternions_);
  tangent_.plus(out, dx_, out);
  core::normalize_quaternions(out, quaternions_);
}

// ---------------------------------------------------------------------------------------------
// ManifoldEkf

ManifoldEkf::ManifoldEkf(const core::Model& model, const Eigen::VectorXd& q, const Eigen::VectorXd& r)
    : rk4_(model),
      tangent_(model),
      quaternions_(model.quaternion_offsets()),
      angles_(angle_directions(model)),
      nx_(model.nx()),
      ndx_(model.ndx()),
      llt_(model.ndx()) {
  if (q.size() != ndx_ || r.size() != ndx_) throw core::ValidationError("ekf", "q and r need the model's ndx entries");
  q2_ = q.cwiseMax(kMinSigma).cwiseAbs2();
  r2_ = r.cwiseMax(kMinSigma).cwiseAbs2();
  x_ = Eigen::VectorXd::Zero(nx_);
  x_next_ = x_;
  x_saved_ = x_;
  z_ = Eigen::VectorXd::Zero(ndx_);
  dx_ = z_;
  P_ = Eigen::MatrixXd::Identity(ndx_, ndx_);
  P_saved_ = P_;
  A_ = Eigen::MatrixXd::Zero(nx_, nx_);
  B_ = Eigen::MatrixXd::Zero(nx_, model.nu());
  AE_ = Eigen::MatrixXd::Zero(nx_, ndx_);
  for (Eigen::MatrixXd* m : {&F_, &S_, &Kt_, &IK_, &tmp_}) *m = Eigen::MatrixXd::Zero(ndx_, ndx_);
}

void ManifoldEkf::reset(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& sigma0) {
  x_ = x;
  core::normalize_quaternions(x_, quaternions_);
  P_.setZero();
  P_.diagonal() = sigma0.cwiseMax(kMinSigma).cwiseAbs2();
}

void ManifoldEkf::predict(const Eigen::Ref<const Eigen::VectorXd>& u, std::span<const double> p, double h) {
  if (!(h > 0.0)) return;
  const int steps = static_cast<int>(std::ceil(h / kMaxStep - 1e-9));
  const double dt = h / steps;
  for (int k = 0; k < steps; ++k) {
    rk4_.step_with_sensitivities(x_, u, p, dt, x_next_, A_, B_);
    // F = E(x+)^+ A E(x): the error-state transition on the tangent space.
    tangent_.right_basis(A_, x_, AE_);
    tangent_.left_pseudo_inverse(AE_, x_next_, F_);
    x_ = x_next_;
    tmp_.noalias() = F_ * P_;
    P_.noalias() = tmp_ * F_.transpose();
    P_.diagonal() += q2_ * dt;
  }
}

void ManifoldEkf::propagate(Eigen::Ref<Eigen::VectorXd> x, const Eigen::Ref<const Eigen::VectorXd>& u,
                            std::span<const double> p, double h) {
  if (!(h > 0.0)) return;
  const int steps = static_cast<int>(std::ceil(h / kMaxStep - 1e-9));
  for (int k = 0; k < steps; ++k) {
    rk4_.step(x, u, p, h / steps, x_next_);
    x = x_next_;
  }
}

bool ManifoldEkf::update(const Eigen::Ref<const Eigen::VectorXd>& y) {
  if (!y.allFinite()) return false;
  x_saved_ = x_;
  P_saved_ = P_;
  tangent_.minus(y, x_, z_);
  for (int i : angles_) z_[i] = std::remainder(z_[i], 2.0 * std::numbers::pi);
  S_ = P_;
  S_.diagonal() += r2_;
  llt_.compute(S_);
  // K' = S^-1 P (S and P symmetric).
  Kt_ = P_;
  llt_.solveInPlace(Kt_);
  dx_.noalias() = Kt_.transpose() * z_;
  tangent_.plus(x_, dx_, x_);
  core::normalize_quaternions(x_, quaternions_);
  // Joseph form: P = (I - K) P (I - K)' + K R K'.
  IK_ = -Kt_.transpose();
  IK_.diagonal().array() += 1.0;
  tmp_.noalias() = IK_ * P_;
  P_.noalias() = tmp_ * IK_.transpose();
  tmp_.noalias() = Kt_.transpose() * r2_.asDiagonal();
  P_.noalias() += tmp_ * Kt_;
  tmp_ = P_.transpose();
  P_ = 0.5 * (P_ + tmp_);
  if (llt_.info() != Eigen::Success || !x_.allFinite() || !P_.allFinite()) {
    x_ = x_saved_;
    P_ = P_saved_;
    return false;
  }
  return true;
}

// ---------------------------------------------------------------------------------------------
// SensingChannel

SensingChannel::SensingChannel(const core::Model& model, const problems::SensorSettings& s, std::uint64_t seed,
                               double ts)
    : settings_(s), sensor_(model, s, seed) {
  if (s.estimator == problems::SensorSettings::Estimator::ekf) {
    const Eigen::VectorXd q = per_tangent_direction(model, [&](const std::string& l) {
      if (l == "p") return s.ekf_q_p;
      if (l == "v") return s.ekf_q_v;
      if (l == kAttitudeLabel) return s.ekf_q_theta;
      return s.ekf_q_w;
    });
    ekf_.emplace(model, q, sensor_.sigma());
  }
  // Samples in flight: those of the delay and of one period, with room to spare.
  const int pending = static_cast<int>(std::ceil(s.rate_hz * (s.delay_s + ts))) + 4;
  pending_t_.assign(static_cast<std::size_t>(pending), 0.0);
  pending_ = Eigen::MatrixXd::Zero(model.nx(), pending);
  // Inputs back to the filter's time: one per period over the delay and a sample interval.
  const int inputs = static_cast<int>(std::ceil((s.delay_s + 1.0 / s.rate_hz) / ts)) + 4;
  input_t_.assign(static_cast<std::size_t>(inputs), 0.0);
  inputs_ = Eigen::MatrixXd::Zero(model.nu(), inputs);
  newest_ = Eigen::VectorXd::Constant(model.nx(), kNaN);
  sample_ = newest_;
  zero_u_ = Eigen::VectorXd::Zero(model.nu());
}

void SensingChannel::observe(double t, const Eigen::Ref<const Eigen::VectorXd>& x, bool corrupt) {
  sensor_.sample(t, x, sample_);
  if (corrupt) sample_[0] = kNaN;
  ++counters_.samples;
  // (The ring never fills with the sizes of the constructor: estimate() drains it every tick.)
  const int slot = push_slot(pending_head_, pending_count_, static_cast<int>(pending_t_.size()));
  pending_t_[static_cast<std::size_t>(slot)] = t;
  pending_.col(slot) = sample_;
}

void SensingChannel::command(double t, const Eigen::Ref<const Eigen::VectorXd>& u) {
  const int cap = static_cast<int>(input_t_.size());
  if (input_count_ > 0) {
    const int last = (input_head_ + input_count_ - 1) % cap;
    if (std::abs(input_t_[static_cast<std::size_t>(last)] - t) <= kTimeTolerance) {
      inputs_.col(last) = u;  // the same instant: the newer command wins
      return;
    }
  }
  const int slot = push_slot(input_head_, input_count_, cap);
  input_t_[static_cast<std::size_t>(slot)] = t;
  inputs_.col(slot) = u;
}

int SensingChannel::input_at(double t) const {
  // The newest input whose time is <= t (the oldest when t precedes every one); -1 without any.
  const int cap = static_cast<int>(input_t_.size());
  int found = input_count_ > 0 ? input_head_ : -1;
  for (int k = 0; k < input_count_; ++k) {
    const int slot = (input_head_ + k) % cap;
    if (input_t_[static_cast<std::size_t>(slot)] <= t + kTimeTolerance) found = slot;
  }
  return found;
}

template <class Step>
void SensingChannel::over_inputs(double from, double to, const Step& step) const {
  const int cap = static_cast<int>(input_t_.size());
  while (from < to - kTimeTolerance) {
    const int slot = input_at(from);
    double end = to;
    for (int k = 0; k < input_count_; ++k) {
      const double ti = input_t_[static_cast<std::size_t>((input_head_ + k) % cap)];
      if (ti > from + kTimeTolerance) {
        end = std::min(end, ti);
        break;
      }
    }
    if (slot >= 0) step(inputs_.col(slot), end - from);
    else step(zero_u_, end - from);
    from = end;
  }
}

void SensingChannel::filter_to(double t, std::span<const double> p) {
  over_inputs(t_filter_, t, [&](const auto& u, double h) { ekf_->predict(u, p, h); });
  t_filter_ = std::max(t_filter_, t);
  // Inputs older than the one in effect now are no longer needed.
  const int cap = static_cast<int>(input_t_.size());
  while (input_count_ >= 2 && input_t_[static_cast<std::size_t>((input_head_ + 1) % cap)] <= t_filter_ + kTimeTolerance) {
    input_head_ = (input_head_ + 1) % cap;
    --input_count_;
  }
}

void SensingChannel::estimate(double t, std::span<const double> p, Eigen::Ref<Eigen::VectorXd> out) {
  const int cap = static_cast<int>(pending_t_.size());
  while (pending_count_ > 0 &&
         pending_t_[static_cast<std::size_t>(pending_head_)] + settings_.delay_s <= t + kTimeTolerance) {
    const double ts = pending_t_[static_cast<std::size_t>(pending_head_)];
    const auto y = pending_.col(pending_head_);
    newest_ = y;
    arrived_ = true;
    if (!ekf_) {
      ++counters_.fused;
    } else if (!initialized_) {
      if (y.allFinite()) {
        ekf_->reset(y, sensor_.sigma());
        t_filter_ = ts;
        initialized_ = true;
        ++counters_.fused;
      } else {
        ++counters_.rejected;
      }
    } else {
      filter_to(ts, p);
      if (ekf_->update(y)) ++counters_.fused;
      else ++counters_.rejected;
    }
    pending_head_ = (pending_head_ + 1) % cap;
    --pending_count_;
  }
  if (!ekf_ || !initialized_) {
    // Before any sample has arrived (a delay at the start): the first one, as a known start.
    if (!arrived_ && pending_count_ > 0) out = pending_.col(pending_head_);
    else out = newest_;
    return;
  }
  // The estimate at the newest fused sample, predicted to t (the covariance is not needed there).
  out = ekf_->state();
  over_inputs(t_filter_, t, [&](const auto& u, double h) { ekf_->propagate(out, u, p, h); });
}

}  // namespace ocplab::control
