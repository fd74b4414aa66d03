// The declarative tables of the scenario's scalar sections: one row per key
// (member, parser, check, default from the struct, one-line doc).  The reader
// (scenario.cpp), the writer (scenario_yaml.cpp) and the docs test use them.
#include "core/transcription_kind.hpp"
#include "problems/scenario.hpp"

namespace ocplab::problems {
namespace {

// Upper limits of the horizons (docs/scenarios.md): the OCPs store every knot, so
// an absurd count (knots: 999999999) would be an allocation of gigabytes, not a plan.
constexpr int kMaxKnots = 100000;
constexpr int kMaxControllerN = 10000;
using R = core::RealRange;

}  // namespace

const core::EnumTable<DelayMode>& delay_table() {
  static const core::EnumTable<DelayMode> table(
      "delay mode", {{DelayMode::measured, "measured"}, {DelayMode::constant, "constant"}, {DelayMode::zero, "zero"}});
  return table;
}

const core::EnumTable<ScenarioCost::Type>& cost_type_table() {
  using T = ScenarioCost::Type;
  static const core::EnumTable<T> table("cost type", {{T::lqr_tracking, "lqr_tracking"}, {T::nmpc, "nmpc"}});
  return table;
}

const core::EnumTable<core::AttitudeResidual>& attitude_residual_table() {
  using A = core::AttitudeResidual;
  static const core::EnumTable<A> table(
      "attitude residual",
      {{A::raw, "raw"}, {A::dtheta, "dtheta"}, {A::psi, "psi"}, {A::e_R, "e_R"}, {A::log, "log"}});
  return table;
}

const core::EnumTable<Scenario::Simulation::Reference>& reference_table() {
  using Ref = Scenario::Simulation::Reference;
  static const core::EnumTable<Ref> table("reference",
                                          {{Ref::plan, "plan"}, {Ref::setpoint, "setpoint"}, {Ref::online, "online"}});
  return table;
}

const core::OptionTable<Scenario>& horizon_table() {
  using T = core::OptionTable<Scenario>;
  static const T table("horizon", {T::integer("knots", &Scenario::knots, 2, kMaxKnots, "N + 1 knots (Table 6.2)"),
                                   T::real("dt", &Scenario::dt, R::positive(), "interval length [s]")});
  return table;
}

const core::OptionTable<Scenario::FreeTime>& free_time_table() {
  using F = Scenario::FreeTime;
  using T = core::OptionTable<F>;
  static const T table("horizon.free_time",
                       {T::real("min", &F::min, R::positive(), "shortest duration T [s] (required)"),
                        T::real("max", &F::max, R::positive(), "longest duration T [s], > min (required)"),
                        T::real("weight", &F::weight, R::nonnegative(), "cost weight * T added")});
  return table;
}

const core::OptionTable<Scenario::Controller>& controller_table() {
  using C = Scenario::Controller;
  using T = core::OptionTable<C>;
  static const T table(
      "controller",
      {T::integer("N", &C::N, 1, kMaxControllerN, "prediction intervals"),
       T::real("ts", &C::ts, R::positive(), "sample time [s]"),
       T::real("W_p", &C::W_p, R::nonnegative(), "eq. 5.33: position weight"),
       T::real("W_theta", &C::W_theta, R::nonnegative(), "attitude (Delta Theta) weight"),
       T::real("W_u", &C::W_u, R::nonnegative(), "input weight"),
       T::real("W_pN", &C::W_pN, R::nonnegative(), "terminal position weight (default W_p)"),
       T::real("W_thetaN", &C::W_thetaN, R::nonnegative(), "terminal attitude weight (default W_theta)"),
       T::enumeration("attitude_error", &C::attitude_error, attitude_residual_table(),
                      "the NMPC's attitude residual (docs/attitude.md)"),
       T::flag("obstacles", &C::obstacles, "impose the obstacles in the NMPC"),
       T::real("obstacle_backoff", &C::obstacle_backoff, R::nonnegative(),
               "added to every obstacle's margin in the NMPC only [m]"),
       T::choice("qp_solver", &C::qp_solver, {"structured", "condensed"}, "the RTI's QP solver"),
       T::choice("scheme", &C::scheme, {"rti", "sqp", "ipopt", "altro", "nlopt-slsqp", "pid", "geometric", "lqr"},
                 "how a control step solves the OCP, or a baseline controller (pid, geometric, lqr)"),
       T::choice("formation", &C::formation, {"distributed", "central"}, "one NMPC per vehicle or one for all"),
       T::real("deadline_s", &C::deadline_s, R::nonnegative(), "feedback deadline [s] (0 = none), < ts")});
  return table;
}

const core::OptionTable<SoftSetting>& soft_setting_table() {
  using T = core::OptionTable<SoftSetting>;
  static const T table("soft constraints (controller.soft, planner.soft)",
                       {T::real("l1", &SoftSetting::l1, R::nonnegative(), "price per unit of violation (exact above the multipliers)"),
                        T::real("l2", &SoftSetting::l2, R::nonnegative(), "price of the squared violation / 2")});
  return table;
}

const core::OptionTable<BaselineGains>& pid_table() {
  using G = BaselineGains;
  using T = core::OptionTable<G>;
  static const T table(
      "controller.pid (cascaded PID, scheme pid)",
      {T::real("kp", &G::pid_kp, R::positive(), "position error -> acceleration [1/s^2]"),
       T::real("ki", &G::pid_ki, R::nonnegative(), "integrated position error -> acceleration [1/s^3]"),
       T::real("kd", &G::pid_kd, R::positive(), "velocity error -> acceleration [1/s]"),
       T::real("i_limit", &G::pid_i_limit, R::nonnegative(), "bound on each integrated position error [m s]"),
       T::real("k_att", &G::pid_k_att, R::positive(), "rotation-vector error -> body-rate command [1/s]"),
       T::real("k_rate", &G::pid_k_rate, R::positive(), "body-rate error -> angular acceleration [1/s]"),
       T::real("ki_rate", &G::pid_ki_rate, R::nonnegative(), "integrated body-rate error -> angular acceleration [1/s^2]")});
  return table;
}

const core::OptionTable<BaselineGains>& geometric_table() {
  using G = BaselineGains;
  using T = core::OptionTable<G>;
  static const T table("controller.geometric (Lee's SE(3) controller, scheme geometric)",
                       {T::real("kx", &G::geo_kx, R::positive(), "position error -> acceleration [1/s^2]"),
                        T::real("kv", &G::geo_kv, R::positive(), "velocity error -> acceleration [1/s]"),
                        T::real("kr", &G::geo_kr, R::positive(), "attitude error e_R -> angular acceleration [1/s^2]"),
                        T::real("kw", &G::geo_kw, R::positive(), "rate error e_Omega -> angular acceleration [1/s]")});
  return table;
}

const core::OptionTable<BaselineGains>& lqr_table() {
  using G = BaselineGains;
  using T = core::OptionTable<G>;
  static const T table("controller.lqr (discrete LQR about hover, scheme lqr)",
                       {T::real("q_p", &G::lqr_q_p, R::positive(), "position error weight [1/m^2]"),
                        T::real("q_v", &G::lqr_q_v, R::nonnegative(), "velocity error weight [s^2/m^2]"),
                        T::real("q_att", &G::lqr_q_att, R::positive(), "rotation-vector error weight [1/rad^2]"),
                        T::real("q_w", &G::lqr_q_w, R::nonnegative(), "body-rate error weight [s^2/rad^2]"),
                        T::real("r", &G::lqr_r, R::positive(), "weight of each rotor force [1/N^2]")});
  return table;
}

const core::OptionTable<Scenario::Planner>& planner_table() {
  using P = Scenario::Planner;
  using T = core::OptionTable<P>;
  static const T table("planner",
                       {T::choice("backend", &P::backend, {"ipopt", "altro", "rti", "nlopt-slsqp"}, "the offline solver"),
                        T::name_in("transcription", &P::transcription, core::transcription_table(),
                                   "OCP to NLP (default single_shooting with nlopt-slsqp)")});
  return table;
}

const core::OptionTable<Scenario::Simulation>& simulation_table() {
  using S = Scenario::Simulation;
  using T = core::OptionTable<S>;
  static const T table(
      "simulation",
      {T::real("duration", &S::duration, R::nonnegative(), "simulated time [s] (0 = the plan's duration)"),
       T::enumeration("reference", &S::reference, reference_table(), "track the offline plan, set points, or plans made in flight"),
       T::enumeration("delay", &S::delay, delay_table(), "when a new command takes effect after its tick"),
       // Written only with delay: constant (elsewhere it is an error).
       T::custom(
           "delay_s",
           [](S& s, std::string_view text, const std::string& field) {
             const double v = core::parse_real(field, text);
             if (const std::string why = R::nonnegative().check(v); !why.empty()) throw core::ValidationError(field, why);
             s.delay_s = v;
           },
           [](const S& s) { return s.delay == DelayMode::constant ? core::format_real(s.delay_s) : std::string(); },
           [](const S& s) { return R::nonnegative().check(s.delay_s); }, "[0, controller.ts)",
           "with (and only with) delay: constant [s]"),
       T::custom(
           "seed",
           [](S& s, std::string_view text, const std::string& field) {
             const int v = core::parse_integer(field, text);
             if (v < 0) throw core::ValidationError(field, "must be non-negative");
             s.seed = static_cast<unsigned long long>(v);
           },
           [](const S& s) { return std::to_string(s.seed); }, [](const S&) { return std::string(); }, ">= 0",
           "noise seed")});
  return table;
}

const core::OptionTable<Scenario::Simulation>& noise_table() {
  using S = Scenario::Simulation;
  using T = core::OptionTable<S>;
  static const T table("simulation.noise",
                       {T::real("p", &S::noise_p, R::nonnegative(), "position noise std [m]"),
                        T::real("v", &S::noise_v, R::nonnegative(), "velocity noise std [m/s]"),
                        T::real("theta", &S::noise_theta, R::nonnegative(), "attitude noise std [rad]"),
                        T::real("w", &S::noise_w, R::nonnegative(), "angular rate noise std [rad/s]")});
  return table;
}

const core::OptionTable<Scenario::Simulation>& plant_table() {
  using S = Scenario::Simulation;
  using T = core::OptionTable<S>;
  static const T table(
      "simulation.plant",
      {T::custom(
           "configuration",
           [](S& s, std::string_view text, const std::string& field) {
             for (const char* n : {"single", "payload", "formation", "pair"}) {
               if (text == n) {
                 s.plant_configuration = n;
                 return;
               }
             }
             throw core::ValidationError(field, "unknown value '" + std::string(text) +
                                                    "' (expected one of: single, payload, formation, pair)");
           },
           [](const S& s) { return s.plant_configuration; }, [](const S&) { return std::string(); },
           "single \\| payload \\| formation \\| pair", "the simulated configuration (default: the model's)"),
       T::flag("drag", &S::drag, "rotor drag in the plant"),
       T::flag("motor_lag", &S::motor_lag, "motor lag in the plant")});
  return table;
}

const core::OptionTable<Scenario::Simulation>& grasp_table() {
  using S = Scenario::Simulation;
  using T = core::OptionTable<S>;
  static const T table("simulation.grasp",
                       {T::real("tolerance_p", &S::grasp_tolerance_p, R::positive(), "arrival distance [m]"),
                        T::real("tolerance_v", &S::grasp_tolerance_v, R::positive(), "arrival speed [m/s]"),
                        T::real("timeout", &S::grasp_timeout, R::positive(),
                                "after the approach plan's end [s]")});
  return table;
}

const core::OptionTable<Scenario::Simulation::Online>& online_table() {
  using O = Scenario::Simulation::Online;
  using T = core::OptionTable<O>;
  static const T table(
      "simulation.online",
      {T::choice("backend", &O::backend, {"ipopt", "altro", "rti", "nlopt-slsqp"}, "the re-plans' solver"),
       T::name_in("transcription", &O::transcription, core::transcription_table(), "for the backends that transcribe"),
       T::real("dt", &O::dt, R::positive(), "the re-plans' interval length [s]"),
       T::real("period_s", &O::period_s, R::nonnegative(), "re-plan this long after the last one started [s] (0: never by time)"),
       T::real("deviation_p", &O::deviation_p, R::nonnegative(),
               "re-plan when the position is this far from the plan's [m] (0: off)"),
       T::real("obstacle_shift", &O::obstacle_shift, R::nonnegative(),
               "re-plan when an obstacle moved this far from the plan's snapshot, or appeared or vanished [m] (0: off)"),
       T::real("min_horizon_s", &O::min_horizon_s, R::positive(),
               "a re-plan ends at the scenario's (knots - 1) dt, or this long after its start if later [s]"),
       T::choice("obstacles", &O::obstacles, {"snapshot", "predicted"},
                 "what the planner knows of moving obstacles: where they are, or their motion"),
       T::flag("replan", &O::replan, "re-plan in flight (false: the first plan only)"),
       T::flag("synchronous", &O::synchronous,
               "plan in the loop's thread at the trigger tick, used latency_s later (deterministic)"),
       T::real("latency_s", &O::latency_s, R::nonnegative(), "synchronous: the plan is used from this long after its start [s]"),
       T::real("timeout_s", &O::timeout_s, R::nonnegative(),
               "a plan that takes longer is discarded [s] (0: period_s; none without a period)")});
  return table;
}

const core::EnumTable<SensorSettings::Model>& sensor_model_table() {
  using M = SensorSettings::Model;
  static const core::EnumTable<M> table("sensor model", {{M::ideal, "ideal"}, {M::odometry, "odometry"}});
  return table;
}

const core::EnumTable<SensorSettings::Estimator>& estimator_table() {
  using E = SensorSettings::Estimator;
  static const core::EnumTable<E> table("estimator", {{E::none, "none"}, {E::ekf, "ekf"}});
  return table;
}

const core::OptionTable<SensorSettings>& sensor_table() {
  using S = SensorSettings;
  using T = core::OptionTable<S>;
  const R rate{0.0, 1e4, true, false, true};
  static const T table(
      "simulation.sensor",
      {T::enumeration("model", &S::model, sensor_model_table(),
                      "ideal (exact samples) or odometry (RotorS-like preset); sets the other keys' defaults"),
       T::real("rate_hz", &S::rate_hz, rate, "samples per second [Hz] (from the phase's start)"),
       T::real("delay_s", &S::delay_s, R::closed(0.0, 1.0), "a sample reaches the controller this long after its time [s]"),
       T::real("noise_p", &S::noise_p, R::nonnegative(), "position white noise std per sample [m]"),
       T::real("noise_v", &S::noise_v, R::nonnegative(), "velocity white noise std per sample [m/s]"),
       T::real("noise_theta", &S::noise_theta, R::nonnegative(), "attitude white noise std per sample [rad]"),
       T::real("noise_w", &S::noise_w, R::nonnegative(), "angular rate white noise std per sample [rad/s]"),
       T::real("bias_walk_p", &S::bias_walk_p, R::nonnegative(), "position bias random walk [m/sqrt(s)]"),
       T::real("bias_walk_v", &S::bias_walk_v, R::nonnegative(), "velocity bias random walk [m/s/sqrt(s)]"),
       T::real("bias_walk_theta", &S::bias_walk_theta, R::nonnegative(), "attitude bias random walk [rad/sqrt(s)]"),
       T::real("bias_walk_w", &S::bias_walk_w, R::nonnegative(), "angular rate bias random walk [rad/s/sqrt(s)]"),
       T::enumeration("estimator", &S::estimator, estimator_table(),
                      "none (the newest sample) or ekf (the manifold EKF on the controller's model)"),
       T::real("ekf_q_p", &S::ekf_q_p, R::positive(), "EKF process noise on p [m/sqrt(s)]"),
       T::real("ekf_q_v", &S::ekf_q_v, R::positive(), "EKF process noise on v [m/s/sqrt(s)]"),
       T::real("ekf_q_theta", &S::ekf_q_theta, R::positive(), "EKF process noise on the attitude [rad/sqrt(s)]"),
       T::real("ekf_q_w", &S::ekf_q_w, R::positive(), "EKF process noise on w and every other group [unit/sqrt(s)]")});
  return table;
}

}  // namespace ocplab::problems
