#include "sim/closed_loop.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "core/attitude_error.hpp"
#include "core/validation.hpp"
#include "problems/freeflyer/vehicle.hpp"

namespace ocplab::sim {
namespace fr = problems::freeflyer;

const char* to_string(DelayMode mode) {
  switch (mode) {
    case DelayMode::measured: return "measured";
    case DelayMode::constant: return "constant";
    case DelayMode::zero: return "zero";
  }
  return "?";
}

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
}

TrackingError tracking_error(const Eigen::Ref<const Eigen::VectorXd>& x, const Eigen::Ref<const Eigen::VectorXd>& ref) {
  TrackingError e;
  e.p = (x.segment<3>(0) - ref.segment<3>(0)).norm();
  e.v = (x.segment<3>(3) - ref.segment<3>(3)).norm();
  const core::Quat<double> q{x[6], x[7], x[8], x[9]};
  const core::Quat<double> qr{ref[6], ref[7], ref[8], ref[9]};
  const core::Vec3<double> d = core::attitude_error_dtheta(q, qr);
  e.att = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  e.w = (x.segment<3>(10) - ref.segment<3>(10)).norm();
  return e;
}

ClosedLoop::ClosedLoop(Plant& plant, const ClosedLoopOptions& options)
    : plant_(plant), options_(options), rng_(options.seed) {
  options_.validate();
}

Eigen::VectorXd ClosedLoop::measure(const LoopController& c) const {
  const State13 s = c.measure_cluster ? plant_.cluster_state(plant_.cluster_of(c.measured_body))
                                      : plant_.body_state(c.measured_body);
  return Eigen::VectorXd(s);
}

void ClosedLoop::add_noise(Eigen::VectorXd& x) {
  const MeasurementNoise& n = options_.noise;
  if (!n.any()) return;
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int i = 0; i < 3; ++i) x[i] += n.p * normal(rng_);
  for (int i = 3; i < 6; ++i) x[i] += n.v * normal(rng_);
  if (n.theta > 0.0) {
    const core::Vec3<double> d{n.theta * normal(rng_), n.theta * normal(rng_), n.theta * normal(rng_)};
    const core::Quat<double> q =
        core::quat_normalized(core::quat_plus(core::Quat<double>{x[6], x[7], x[8], x[9]}, d));
    for (int i = 0; i < 4; ++i) x[6 + i] = q[static_cast<std::size_t>(i)];
  }
  for (int i = 10; i < 13; ++i) x[i] += n.w * normal(rng_);
}

void ClosedLoop::bind(std::vector<LoopController> controllers, bool initialize) {
  if (controllers.empty()) throw core::ValidationError("controllers", "at least one controller is needed");
  std::vector<Binding> bindings(controllers.size());
  const std::vector<std::string> bodies = plant_.body_names();
  const std::vector<std::string> vehicles = plant_.vehicle_names();
  for (std::size_t i = 0; i < controllers.size(); ++i) {
    const LoopController& c = controllers[i];
    const std::string field = "controllers[" + std::to_string(i) + "]";
    if (c.mpc == nullptr) throw core::ValidationError(field + ".mpc", "no controller");
    if (std::find(bodies.begin(), bodies.end(), c.measured_body) == bodies.end()) {
      throw core::ValidationError(field + ".measured_body", "the plant has no body '" + c.measured_body + "'");
    }
    if (c.mpc->nx() != 13) {
      throw core::ValidationError(field + ".mpc", "the plant measures free-flyer states (nx 13), the model has nx " +
                                                      std::to_string(c.mpc->nx()));
    }
    Binding& b = bindings[i];
    int rotors = 0;
    for (const std::string& v : c.driven) {
      if (std::find(vehicles.begin(), vehicles.end(), v) == vehicles.end()) {
        throw core::ValidationError(field + ".driven", "the plant has no vehicle '" + v + "'");
      }
      const fr::RigidAssembly& a = plant_.cluster_assembly(plant_.cluster_of(v));
      const int k = a.vehicle_index(v);
      const fr::VehicleDesign& design = a.vehicles[static_cast<std::size_t>(k)].design;
      b.lambda_rpm.push_back(design.lambda_rpm);
      b.rotors.push_back(static_cast<int>(design.rotors.size()));
      rotors += b.rotors.back();
    }
    if (c.input_offset < 0 || c.input_offset + rotors > c.mpc->nu()) {
      throw core::ValidationError(field + ".input_offset", "inputs " + std::to_string(c.input_offset) + ".." +
                                                               std::to_string(c.input_offset + rotors - 1) +
                                                               " exceed the model's " + std::to_string(c.mpc->nu()));
    }
    b.u = Eigen::VectorXd::Zero(c.mpc->nu());
    b.rpm.assign(static_cast<std::size_t>(*std::max_element(b.rotors.begin(), b.rotors.end())), 0.0);
  }
  controllers_ = std::move(controllers);
  bindings_ = std::move(bindings);
  for (LoopController& c : controllers_) {
    if (initialize) c.mpc->initialize(measure(c));
    c.mpc->prepare(plant_.time());
  }
}

void ClosedLoop::apply(std::size_t c, double t) {
  const LoopController& lc = controllers_[c];
  Binding& b = bindings_[c];
  int offset = lc.input_offset;
  for (std::size_t v = 0; v < lc.driven.size(); ++v) {
    const int n = b.rotors[v];
    for (int i = 0; i < n; ++i) {
      b.rpm[static_cast<std::size_t>(i)] = fr::force_to_rpm(b.u[offset + i], b.lambda_rpm[v]);
    }
    for (const Fault& f : options_.faults) {
      if (f.kind == Fault::Kind::rotor_stuck && f.active(t) && f.vehicle == lc.driven[v] && f.rotor < n) {
        b.rpm[static_cast<std::size_t>(f.rotor)] = 0.0;
      }
    }
    plant_.set_commands(lc.driven[v], std::span<const double>(b.rpm.data(), static_cast<std::size_t>(n)));
    offset += n;
  }
}

core::Status ClosedLoop::advance(double dt, bool fail_first, int& retries) {
  core::Status s = fail_first ? core::Status{core::StatusCode::integrator_failure, core::NanOrigin::none, 0,
                                             "injected integrator failure"}
                              : plant_.advance(dt);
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
    Eigen::VectorXd measured = r.x;
    add_noise(measured);
    Binding& b = bindings_[c];
    double stall = 0.0;
    for (const Fault& f : options_.faults) {
      if (!f.active(t) || (f.controller >= 0 && f.controller != static_cast<int>(c))) continue;
      if (f.kind == Fault::Kind::integrator_failure) continue;  // marked below, when it happened
      if (f.kind == Fault::Kind::rotor_stuck) {
        if (std::find(lc.driven.begin(), lc.driven.end(), f.vehicle) != lc.driven.end()) r.fault = to_string(f.kind);
        continue;
      }
      r.fault = to_string(f.kind);
      if (f.kind == Fault::Kind::nan_measurement) measured[0] = std::numeric_limits<double>::quiet_NaN();
      if (f.kind == Fault::Kind::qp_failure) lc.mpc->inject_fault({true, 0.0});
      if (f.kind == Fault::Kind::deadline_overrun) {
        stall = f.stall_s;
        lc.mpc->inject_fault({false, stall});
      }
    }
    r.step = lc.mpc->feedback(t, measured, b.u);
    r.prediction = lc.mpc->solver().states().topRows<3>();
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
    int rotors = 0;
    for (int n : b.rotors) rotors += n;
    r.u = b.u.segment(lc.input_offset, rotors);
    const TrackingError e = tracking_error(r.x, r.x_ref);
    r.e_p = e.p;
    r.e_v = e.v;
    r.e_att = e.att;
    r.e_w = e.w;
    order.emplace_back(delay, c);
    records_.push_back(std::move(r));
  }
  // The plant flies the previous commands until each controller's delay has passed.
  std::sort(order.begin(), order.end());
  bool fail_first = false;
  for (const Fault& f : options_.faults) fail_first = fail_first || (f.kind == Fault::Kind::integrator_failure && f.active(t));
  int retries = 0;
  double now = 0.0;
  auto fly = [&](double until) {
    const core::Status s = advance(until - now, fail_first, retries);
    fail_first = false;
    now = until;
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

}  // namespace ocplab::sim
