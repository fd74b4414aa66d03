#include "control/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/manifold.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

const char* to_string(DelayMode mode) { return problems::delay_table().name(mode).c_str(); }

const char* to_string(Fault::Kind kind) {
  switch (kind) {
    case Fault::Kind::nan_measurement: return "nan_measurement";
    case Fault::Kind::rotor_stuck: return "rotor_stuck";
    case Fault::Kind::qp_failure: return "qp_failure";
    case Fault::Kind::deadline_overrun: return "deadline_overrun";
    case Fault::Kind::integrator_failure: return "integrator_failure";
  }
  return "?";
}

void ClosedLoopOptions::validate() const {
  if (!(ts > 0.0) || !std::isfinite(ts)) throw core::ValidationError("ts", "must be positive and finite");
  if (delay == DelayMode::constant && !(delay_s >= 0.0 && delay_s < ts)) {
    throw core::ValidationError("delay_s", "must lie in [0, ts) (got " + core::format_number(delay_s) + ")");
  }
  if (!(deadline_s >= 0.0 && deadline_s < ts)) {
    throw core::ValidationError("deadline_s", "must lie in [0, ts) (got " + core::format_number(deadline_s) + ")");
  }
  for (std::size_t i = 0; i < faults.size(); ++i) {
    const Fault& f = faults[i];
    const std::string field = "faults[" + std::to_string(i) + "]";
    if (!(f.t_end > f.t_start) || !std::isfinite(f.t_start) || !std::isfinite(f.t_end)) {
      throw core::ValidationError(field, "needs t_start < t_end (finite)");
    }
    if (!(f.stall_s >= 0.0) || !std::isfinite(f.stall_s)) throw core::ValidationError(field + ".stall_s", "must be >= 0");
    if (f.kind == Fault::Kind::rotor_stuck && (f.vehicle.empty() || f.rotor < 0)) {
      throw core::ValidationError(field, "a stuck rotor needs a vehicle and a rotor index >= 0");
    }
  }
  for (const auto& [name, v] : {std::pair{"noise.p", noise.p}, std::pair{"noise.v", noise.v},
                                std::pair{"noise.theta", noise.theta}, std::pair{"noise.w", noise.w}}) {
    if (!(v >= 0.0) || !std::isfinite(v)) throw core::ValidationError(name, "must be non-negative and finite");
  }
  if (sensor) {
    if (noise.any()) {
      throw core::ValidationError("noise", "a sensor replaces the measurement noise (give a sensor or noise, not both)");
    }
    std::string error;
    if (!problems::sensor_table().is_valid(*sensor, &error)) {
      const std::size_t colon = error.find(": ");
      throw core::ValidationError("sensor." + error.substr(0, colon), error.substr(colon + 2));
    }
  }
}

namespace {
constexpr double kSampleTolerance = 1e-9;  // [s] a sample this close to a breakpoint is taken there
}  // namespace

double MeasurementNoise::of(const std::string& label) const {
  if (label == "p") return p;
  if (label == "v") return v;
  if (label == kAttitudeLabel) return theta;
  if (label == "w") return w;
  return 0.0;
}

ClosedLoop::ClosedLoop(sim::System& plant, const ClosedLoopOptions& options)
    : plant_(plant), options_(options), rng_(options.seed) {
  options_.validate();
}

Eigen::VectorXd ClosedLoop::measure(const LoopController& c) const {
  return plant_.measure(c.measured_body, c.measure_cluster);
}

void ClosedLoop::add_noise(std::size_t c, Eigen::VectorXd& x) {
  const MeasurementNoise& n = options_.noise;
  if (!n.any()) return;
  Binding& b = bindings_[c];
  std::normal_distribution<double> normal(0.0, 1.0);
  // One tangent direction per component, drawn group by group in the model's order.
  b.noise.setZero();
  int dx = 0;
  for (int i = 0; i < b.errors.size(); ++i) {
    const core::StateGroup& g = b.errors.group(i);
    const int size = g.kind == core::GroupKind::quaternion ? 3 : g.size;
    const double sigma = n.of(b.errors.labels()[static_cast<std::size_t>(i)]);
    const int first = b.tangent.tangent_index(g.offset) >= 0 ? b.tangent.tangent_index(g.offset) : dx;
    if (sigma > 0.0) {
      for (int k = 0; k < size; ++k) b.noise[first + k] = sigma * normal(rng_);
    }
    dx = first + size;
  }
  b.tangent.plus(x, b.noise, x);
  core::normalize_quaternions(x, b.quaternions);
}

void ClosedLoop::bind(std::vector<LoopController> controllers, bool initialize) {
  if (controllers.empty()) throw core::ValidationError("controllers", "at least one controller is needed");
  std::vector<Binding> bindings(controllers.size());
  const std::vector<std::string> bodies = plant_.points();
  const std::vector<std::string> actuators = plant_.actuators();
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const LoopController& c = controllers[i];
    const std::string field = "controllers[" + std::to_string(i) + "]";
    if (c.mpc == nullptr) throw core::ValidationError(field + ".mpc", "no controller");
    if (std::find(bodies.begin(), bodies.end(), c.measured_body) == bodies.end()) {
      throw core::ValidationError(field + ".measured_body", "the system has no point '" + c.measured_body + "'");
    }
    const Eigen::VectorXd x = plant_.measure(c.measured_body, c.measure_cluster);
    if (x.size() != c.mpc->nx()) {
      throw core::ValidationError(field + ".mpc", "the system measures " + std::to_string(x.size()) +
                                                      " states at '" + c.measured_body + "', the model has nx " +
                                                      std::to_string(c.mpc->nx()));
    }
    Binding& b = bindings[i];
    int inputs = 0;
    for (const std::string& v : c.driven) {
      if (std::find(actuators.begin(), actuators.end(), v) == actuators.end()) {
        throw core::ValidationError(field + ".driven", "the system has no actuator '" + v + "'");
      }
      b.inputs.push_back(plant_.actuator_inputs(v));
      inputs += b.inputs.back();
    }
    if (c.input_offset < 0 || c.input_offset + inputs > c.mpc->nu()) {
      throw core::ValidationError(field + ".input_offset", "inputs " + std::to_string(c.input_offset) + ".." +
                                                               std::to_string(c.input_offset + inputs - 1) +
                                                               " exceed the model's " + std::to_string(c.mpc->nu()));
    }
    const core::Model& model = c.mpc->ocp().model();
    b.u = Eigen::VectorXd::Zero(c.mpc->nu());
    b.applied = Eigen::VectorXd::Zero(*std::max_element(b.inputs.begin(), b.inputs.end()));
    b.errors = TrackingErrors(model);
    b.tangent = core::TangentSpace(model);
    b.quaternions = model.quaternion_offsets();
    b.noise = Eigen::VectorXd::Zero(model.ndx());
    b.position = b.errors.index("p") >= 0 ? b.errors.group(b.errors.index("p")) : core::StateGroup{};
    if (options_.sensor) {
      // Independent, reproducible streams per controller.
      const std::uint64_t seed = options_.seed * 0x9E3779B97F4A7C15ULL + (i + 1) * 0xBF58476D1CE4E5B9ULL;
      b.sensing = std::make_unique<SensingChannel>(model, *options_.sensor, seed, options_.ts);
      b.fed = Eigen::VectorXd::Zero(model.nx());
    }
  }
  controllers_ = std::move(controllers);
  bindings_ = std::move(bindings);
  if (options_.sensor) {
    sample_t0_ = plant_.time();
    next_sample_ = 0;
    sample_all();
    for (Binding& b : bindings_) b.sensing->command(plant_.time(), b.u);
  }
  for (std::size_t c = 0; c < controllers_.size(); ++c) {
    LoopController& lc = controllers_[c];
    if (initialize) {
      // The guess from what the controller knows (its first estimate; the true state
      // only when that is not finite, e.g. a NaN fault at the start).
      Binding& b = bindings_[c];
      if (b.sensing) b.sensing->estimate(plant_.time(), lc.mpc->ocp().parameters(), b.fed);
      lc.mpc->initialize(b.sensing && b.fed.allFinite() ? b.fed : measure(lc));
    }
    lc.mpc->prepare(plant_.time());
  }
}

void ClosedLoop::sample_all() {
  const double at = sample_time(next_sample_);
  for (std::size_t c = 0; c < controllers_.size(); ++c) {
    bool corrupt = false;
    for (const Fault& f : options_.faults) {
      corrupt = corrupt || (f.kind == Fault::Kind::nan_measurement && f.active(at) &&
                            (f.controller < 0 || f.controller == static_cast<int>(c)));
    }
    bindings_[c].sensing->observe(at, measure(controllers_[c]), corrupt);
  }
  ++next_sample_;
}

SensingCounters ClosedLoop::sensing_counters() const {
  SensingCounters out;
  for (const Binding& b : bindings_) {
    if (b.sensing) out += b.sensing->counters();
  }
  return out;
}

void ClosedLoop::apply(std::size_t c, double t) {
  const LoopController& lc = controllers_[c];
  Binding& b = bindings_[c];
  int offset = lc.input_offset;
  for (std::size_t v = 0; v < lc.driven.size(); ++v) {
    const int n = b.inputs[v];
    b.applied.head(n) = b.u.segment(offset, n);
    for (const Fault& f : options_.faults) {
      if (f.kind == Fault::Kind::rotor_stuck && f.active(t) && f.vehicle == lc.driven[v] && f.rotor < n) {
        b.applied[f.rotor] = 0.0;
      }
    }
    plant_.apply(lc.driven[v], std::span<const double>(b.applied.data(), static_cast<std::size_t>(n)));
    offset += n;
  }
}

core::Status ClosedLoop::advance(double dt, bool fail_first, int& retries, double hold) {
  core::Status s = fail_first ? core::Status{core::StatusCode::integrator_failure, core::NanOrigin::none, 0,
                                             "injected integrator failure"}
                              : (hold > dt ? plant_.advance_to_output(dt, hold) : plant_.advance(dt));
  if (s.ok()) return s;
  // The plant is back where it was: integrate the interval again in four restarted
  // sub-steps (a step-size or Newton failure rarely survives the restarts).
  ++retries;
  for (int i = 0; i < 4; ++i) {
    s = plant_.advance(0.25 * dt);
    if (!s.ok()) return s;
  }
  return s;
}

core::Status ClosedLoop::step() {
  if (controllers_.empty()) return {core::StatusCode::invalid_input, core::NanOrigin::none, 0, "no controllers bound"};
  const double t = plant_.time();
  const double ts = options_.ts;
  const std::size_t first = records_.size();
  std::vector<std::pair<double, std::size_t>> order;  // (delay, controller)
  order.reserve(controllers_.size());
  for (std::size_t c = 0; c < controllers_.size(); ++c) {
    LoopController& lc = controllers_[c];
    LoopRecord r;
    r.t = t;
    r.controller = static_cast<int>(c);
    r.x = measure(lc);
    Binding& b = bindings_[c];
    Eigen::VectorXd measured;
    if (b.sensing) {
      b.sensing->estimate(t, lc.mpc->ocp().parameters(), b.fed);
      measured = b.fed;
    } else {
      measured = r.x;
      add_noise(c, measured);
    }
    double stall = 0.0;
    for (const Fault& f : options_.faults) {
      if (!f.active(t) || (f.controller >= 0 && f.controller != static_cast<int>(c))) continue;
      if (f.kind == Fault::Kind::integrator_failure) continue;  // marked below, when it happened
      if (f.kind == Fault::Kind::rotor_stuck) {
        if (std::find(lc.driven.begin(), lc.driven.end(), f.vehicle) != lc.driven.end()) r.fault = to_string(f.kind);
        continue;
      }
      r.fault = to_string(f.kind);
      // With a sensor the fault corrupts its samples instead (sample_all).
      if (f.kind == Fault::Kind::nan_measurement && !b.sensing) measured[0] = std::numeric_limits<double>::quiet_NaN();
      if (f.kind == Fault::Kind::qp_failure) lc.mpc->inject_fault({true, 0.0});
      if (f.kind == Fault::Kind::deadline_overrun) {
        stall = f.stall_s;
        lc.mpc->inject_fault({false, stall});
      }
    }
    r.step = lc.mpc->feedback(t, measured, b.u);
    if (options_.after_feedback) options_.after_feedback(records_.size(), static_cast<int>(c), r.step, *lc.mpc);
    r.prediction = Eigen::Matrix3Xd::Zero(3, lc.mpc->solver().states().cols());
    if (b.position.size > 0) {
      const int rows = std::min(3, b.position.size);
      r.prediction.topRows(rows) = lc.mpc->solver().states().middleRows(b.position.offset, rows);
    }
    const std::span<const double> ref = lc.mpc->ocp().stage_data(0);
    r.x_ref = Eigen::Map<const Eigen::VectorXd>(ref.data(), lc.mpc->nx());
    double delay = stall;
    switch (options_.delay) {
      case DelayMode::measured: delay += r.step.feedback_s; break;
      case DelayMode::constant: delay += options_.delay_s; break;
      case DelayMode::zero: break;
    }
    // Past the deadline the controller gave up and issued its fallback then.
    if (options_.deadline_s > 0.0) delay = std::min(delay, options_.deadline_s);
    if (!(delay < ts)) {
      r.overrun = true;
      delay = ts;
    }
    r.delay_s = delay;
    if (b.sensing) {
      b.sensing->command(t + delay, b.u);  // an overrun's at t + ts
      r.estimate_errors.resize(b.errors.size());
      r.sample_errors.resize(b.errors.size());
      b.errors.evaluate(r.x, measured, r.estimate_errors);
      b.errors.evaluate(r.x, b.sensing->newest_sample(), r.sample_errors);
    }
    int inputs = 0;
    for (int n : b.inputs) inputs += n;
    r.u = b.u.segment(lc.input_offset, inputs);
    r.errors.resize(b.errors.size());
    b.errors.evaluate(r.x, r.x_ref, r.errors);
    const int ip = b.errors.index("p"), ia = b.errors.index(kAttitudeLabel);
    r.e_p = ip >= 0 ? r.errors[ip] : 0.0;
    r.e_att = ia >= 0 ? r.errors[ia] : 0.0;
    order.emplace_back(delay, c);
    records_.push_back(std::move(r));
  }
  // The plant flies the previous commands until each controller's delay has passed.
  std::sort(order.begin(), order.end());
  bool fail_first = false;
  for (const Fault& f : options_.faults) fail_first = fail_first || (f.kind == Fault::Kind::integrator_failure && f.active(t));
  int retries = 0;
  double now = 0.0;
  // Flies to `until` (from t), taking the sensor's samples on the way: at a sample
  // inside the stretch the plant stops at an output point (no integrator restart).
  auto fly = [&](double until) {
    core::Status s;
    while (options_.sensor && s.ok() && sample_time(next_sample_) - t < until - kSampleTolerance) {
      const double at = sample_time(next_sample_) - t;
      s = advance(at - now, fail_first, retries, until - now);  // the commands hold until `until`
      fail_first = false;
      now = at;
      if (s.ok()) sample_all();
    }
    if (!s.ok()) return s;
    s = advance(until - now, fail_first, retries);
    fail_first = false;
    now = until;
    if (s.ok() && options_.sensor && std::abs(sample_time(next_sample_) - t - until) <= kSampleTolerance) sample_all();
    return s;
  };
  for (const auto& [delay, c] : order) {
    if (delay >= ts) continue;  // overrun: the command takes effect at the next tick
    if (delay > now) {
      const core::Status s = fly(delay);
      if (!s.ok()) {
        records_.resize(first);
        return s;
      }
    }
    apply(c, t);
  }
  const core::Status s = fly(ts);
  if (!s.ok()) {
    records_.resize(first);
    return s;
  }
  for (const auto& [delay, c] : order) {
    if (delay >= ts) apply(c, t);
  }
  for (std::size_t k = first; k < records_.size(); ++k) {
    records_[k].integrator_retries = retries;
    if (retries > 0 && records_[k].fault[0] == '\0') records_[k].fault = to_string(Fault::Kind::integrator_failure);
  }
  ++ticks_;
  for (LoopController& lc : controllers_) {
    lc.mpc->shift();
    lc.mpc->prepare(plant_.time());
  }
  return {};
}

core::Status ClosedLoop::run_until(double t_end) {
  while (plant_.time() + 0.5 * options_.ts < t_end) {
    const core::Status s = step();
    if (!s.ok()) return s;
  }
  return {};
}

}  // namespace ocplab::control
