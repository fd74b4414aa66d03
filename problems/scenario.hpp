#pragma once
// Scenarios: the thesis's offline problems (and any other) as strict YAML files
// (schema: docs/scenarios.md).  load_scenario() reads every value through the
// YamlReader, rejects unknown keys and bad values with "<file>:<line>: <field path>:
// <reason>", builds the planning OCP once to check it (a start inside an
// obstacle is a load error located at that obstacle) and returns the resolved
// Scenario; build_planning_ocp() turns it into the core::Ocp the planners solve.
#include <Eigen/Core>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/costs.hpp"
#include "core/ocp.hpp"
#include "core/option_table.hpp"
#include "problems/delay_mode.hpp"
#include "problems/model_family.hpp"
#include "problems/sensor_settings.hpp"

namespace ocplab::problems {

/// The objective: tracking residuals towards `reference` with diagonal weights.
struct ScenarioCost {
  enum class Type {
    lqr_tracking,  // ALTRO's LQR tracking cost (eqs. 5.36-5.39); default attitude raw, terminal_factor 10
    nmpc,          // the NMPC cost (eq. 5.33); default attitude dtheta, terminal_factor 1
  };
  Type type = Type::lqr_tracking;
  core::AttitudeResidual attitude = core::AttitudeResidual::raw;
  /// Stage segments (state groups and "u" for the input), in file order; weight 0 entries kept.
  std::vector<core::ResidualSegment> stage;
  /// Terminal segments (state groups only): terminal_factor x stage, or explicit weights.
  std::vector<core::ResidualSegment> terminal;
  /// The state reference x_f of every stage (nx): cost.reference, else the goal's
  /// groups, else zero (identity for quaternions).  The input reference is zero.
  Eigen::VectorXd reference;
};

/// Box bounds in model units (rpm already converted to N); +-inf = unbounded.
struct ScenarioBounds {
  Eigen::VectorXd state_lower, state_upper;  // nx, applied at k = 1..N
  Eigen::VectorXd input_lower, input_upper;  // nu, applied at k = 0..N-1
  std::vector<std::string> groups;           // the bounded groups ("u" included), in file order
};

/// The baseline controllers' gains (controller.pid, controller.geometric,
/// controller.lqr; control/baseline.hpp).  Position and attitude gains act on
/// accelerations (per unit mass, per unit inertia), so the payload
/// configurations keep the same bandwidths; the defaults fly every shipped
/// experiment (docs/energy.md).
struct BaselineGains {
  // pid: cascaded position (PID) -> attitude (P, a body-rate command) -> rate (PI).
  double pid_kp = 1.5;       // [1/s^2] position error -> acceleration
  double pid_ki = 0.3;       // [1/s^3] integrated position error -> acceleration
  double pid_kd = 2.5;       // [1/s] velocity error -> acceleration
  double pid_i_limit = 0.2;  // [m s] bound on each component of the integrated position error
  double pid_k_att = 2.0;    // [1/s] rotation-vector error -> body-rate command
  double pid_k_rate = 6.0;   // [1/s] body-rate error -> angular acceleration
  double pid_ki_rate = 0.0;  // [1/s^2] integrated body-rate error -> angular acceleration
  // geometric: Lee, Leok and McClamroch's SE(3) tracking law, fully actuated.
  double geo_kx = 1.0;  // [1/s^2] position
  double geo_kv = 2.0;  // [1/s] velocity
  double geo_kr = 4.0;  // [1/s^2] attitude (e_R)
  double geo_kw = 4.0;  // [1/s] body rate (e_Omega)
  // lqr: infinite-horizon discrete LQR about hover; stage cost e'Qe + u'Ru on the
  // tangent-space error (reference body axes) and the rotor forces.
  double lqr_q_p = 100.0;   // [1/m^2]
  double lqr_q_v = 10.0;    // [s^2/m^2]
  double lqr_q_att = 100.0; // [1/rad^2]
  double lqr_q_w = 10.0;    // [s^2/rad^2]
  double lqr_r = 1.0;       // [1/N^2] per rotor force
};

struct Scenario {
  std::string name;         // `name`, default the file's stem
  std::string description;  // `description`, default ""
  std::string file;         // the path it was loaded from ("" when loaded from a string)
  /// The text it was read from, as written (control::apply_overrides edits it); "" when built in code.
  std::string source_yaml;
  std::string model_family = "freeflyer";
  ModelSetup model;
  std::string model_yaml;  // the model section as read (for scenario_yaml); "" when built in code
  int knots = 1001;  // horizon.knots: N + 1 knots = N intervals (Table 6.2)
  double dt = 0.1;   // horizon.dt [s] (Table 6.2)
  /// horizon.free_time: the duration T a decision variable in [min, max] (the
  /// intervals equal, dt = T / (knots - 1)) with the cost weight * T added; horizon.dt
  /// then only sets the nominal grid and the guess T = clamp((knots - 1) dt, min, max).
  /// build_planning_ocp scales the dynamics by T (core/time_scaling.hpp).
  struct FreeTime {
    double min = 0.0;     // [s], > 0
    double max = 0.0;     // [s], > min
    double weight = 1.0;  // >= 0
  };
  std::optional<FreeTime> free_time;
  Eigen::VectorXd initial_state;
  Eigen::VectorXd goal_state;   // nx; meaningful where goal_mask
  std::vector<bool> goal_mask;  // nx; true for the components of the goal's groups (all false: no goal)
  ScenarioCost cost;
  ScenarioBounds bounds;
  std::vector<core::SphereObstacle> obstacles;

  /// The online NMPC settings (Sec. 6.3.2), used by the closed loop.
  struct Controller {
    int N = 20;         // prediction horizon (intervals)
    double ts = 0.1;    // sample time [s]
    double W_p = 20.0;  // eq. 5.33 weights: position, attitude (Delta Theta), input, terminal
    double W_theta = 20.0;
    double W_u = 1.0;
    double W_pN = 20.0;      // default W_p
    double W_thetaN = 20.0;  // default W_theta
    /// controller.attitude_error: the NMPC's attitude residual on a quaternion
    /// orientation (dtheta, psi, e_R, log; docs/attitude.md).
    core::AttitudeResidual attitude_error = core::AttitudeResidual::dtheta;
    /// The NMPC's own box bounds (controller.bounds); absent: the scenario's bounds.
    /// Sec. 6.3.1: a controller that tracks a feasible plan drops the plan's bounds.
    ScenarioBounds bounds;
    bool obstacles = true;                   // impose the obstacles in the NMPC (hard constraints)
    /// Added to every obstacle's margin in the NMPC only [m] (not in planning, not in the
    /// clearance a run reports): room for measurement noise and unmodelled forces, which
    /// otherwise let the true position dip below a barrier the NMPC keeps on the measured one.
    double obstacle_backoff = 0.0;
    std::string qp_solver = "structured";    // structured | condensed
    /// How a control step solves the OCP: rti | sqp | ipopt | altro | nlopt-slsqp (MpcOptions::scheme).
    std::string scheme = "rti";
    std::string formation = "distributed";   // distributed (one NMPC per vehicle) | central
    double deadline_s = 0.0;                 // feedback deadline [s] (0 = none): late -> shifted previous
    /// controller.soft: the NMPC's obstacles and state bounds as exact-penalty soft
    /// constraints (nullopt: hard), so that a state measured inside a barrier is
    /// steered out instead of making the QP infeasible.  rti and sqp only.
    std::optional<core::SoftPenalty> soft_obstacles, soft_state_bounds;
    /// controller.options: the control step's solver options as text, parsed when the
    /// controller is built (scheme rti or sqp: the rti table of docs/options.md; an NLP
    /// scheme: that backend's).  qp_solver and feedback_deadline_s are controller.qp_solver
    /// and controller.deadline_s.
    std::vector<std::pair<std::string, std::string>> options;
    /// controller.pid, controller.geometric, controller.lqr: the baseline schemes' gains.
    BaselineGains baseline;
  } controller;

  /// The closed-loop experiment (`ocplab run`), Sec. 6.3.2.
  struct Simulation {
    enum class Reference { plan, setpoint, online };
    using Delay = DelayMode;
    struct Waypoint {
      double t = 0.0;           // from this time on [s]
      Eigen::VectorXd state;    // nx: the set point (groups not given: the previous set point)
    };
    double duration = 0.0;      // [s]; 0 = the plan's duration (knots - 1) dt
    Reference reference = Reference::plan;
    std::vector<Waypoint> waypoints;  // reference setpoint; empty = the goal (else the initial state)
    Delay delay = Delay::measured;
    double delay_s = 0.0;       // for Delay::constant, < controller.ts
    /// Standard deviations of the measurement noise (per component): p [m], v [m/s],
    /// theta [rad] (a rotation vector applied to q), w [rad/s].
    double noise_p = 0.0, noise_v = 0.0, noise_theta = 0.0, noise_w = 0.0;
    unsigned long long seed = 1;  // of the noise and of the sensor
    /// simulation.sensor (control/sensing.hpp): sampled, noisy, biased measurements and an
    /// optional state estimate feed the controllers; absent: the exact state at each tick
    /// (plus simulation.noise, which a sensor replaces: the two are exclusive).
    std::optional<SensorSettings> sensor;
    /// The simulated system (freeflyer family): its configuration ("" = the model's),
    /// rotor drag and motor lag of the plant.
    std::string plant_configuration;
    bool drag = true;
    bool motor_lag = true;
    /// A second phase (the formation's transport after its approach, Sec. 6.6): a
    /// scenario file or shipped name, entered when the grasp succeeds.
    std::string then;
    double grasp_tolerance_p = 0.05;  // every vehicle within this of its pickup position [m]
    double grasp_tolerance_v = 0.05;  // and slower than this relative to it [m/s]
    double grasp_timeout = 30.0;      // [s] after the approach plan's end: no grasp = failure
    /// reference online (simulation.online, control/online_planner.hpp): a slow planner
    /// re-plans from the measured state while the NMPC tracks its latest finished plan.
    struct Online {
      std::string backend = "altro";                    // any planner backend
      std::string transcription = "multiple_shooting";  // for the backends that transcribe
      double dt = 0.5;             // the re-plans' interval [s]
      double period_s = 5.0;       // re-plan this long after the last re-plan started [s] (0: never by time)
      double deviation_p = 0.25;   // ... or when the position is this far from the plan's [m] (0: off)
      double obstacle_shift = 0.25;  // ... or when an obstacle moved this far since the plan's snapshot [m] (0: off)
      double min_horizon_s = 10.0;   // the re-plan's horizon ends at the scenario's (knots-1) dt, or this long after now
      std::string obstacles = "snapshot";  // snapshot (frozen where they are) | predicted (their known motion)
      bool replan = true;          // false: the first plan only
      bool synchronous = false;    // plan in the loop's thread at the trigger tick (deterministic), else in its own thread
      double latency_s = 0.0;      // synchronous: the plan is used from this long after its start [s]
      double timeout_s = 0.0;      // a plan later than this [s] is discarded (0: period_s; no limit without a period)
    } online;
  } simulation;

  /// How to plan offline.
  struct Planner {
    std::string backend = "ipopt";                    // ipopt | altro | rti | nlopt-slsqp
    std::string transcription = "multiple_shooting";  // multiple_shooting | collocation | single_shooting
    /// Raw backend options in file order; the backend validates names and values.
    std::vector<std::pair<std::string, std::string>> options;
    /// planner.soft: the planning OCP's obstacles and state bounds as exact-penalty soft
    /// constraints (nullopt: hard), as controller.soft for the NMPC; every planner
    /// backend prices them (ipopt and nlopt-slsqp with slack variables, altro in its
    /// augmented Lagrangian, rti in its QPs).  Part of the plan's inputs (planning_yaml).
    std::optional<core::SoftPenalty> soft_obstacles, soft_state_bounds;
  } planner;

  /// Source locations: scenario field path ("obstacles[0]", "goal.p", "bounds.u", ...)
  /// -> "<file>:<line>: <path>".  Empty for scenarios built in code.
  std::map<std::string, std::string> locations;

  /// The location of `field` (or of its closest recorded parent), else the file name.
  [[nodiscard]] std::string where(const std::string& field) const;
};

// The declarative tables of the scenario's scalar sections (docs/scenarios.md):
// the reader, scenario_yaml() and the docs test use them.
const core::EnumTable<ScenarioCost::Type>& cost_type_table();
const core::EnumTable<core::AttitudeResidual>& attitude_residual_table();
const core::EnumTable<Scenario::Simulation::Reference>& reference_table();
const core::OptionTable<Scenario>& horizon_table();                    // horizon
const core::OptionTable<Scenario::FreeTime>& free_time_table();       // horizon.free_time
const core::OptionTable<Scenario::Controller>& controller_table();     // controller (but bounds, soft)
/// controller.soft.<family>: its prices as read (defaults: an L1 price well above the
/// NMPC's obstacle multipliers, tens on the thesis's problems, so that the penalty is
/// exact; an L2 price that keeps the slack's Newton step well scaled).
struct SoftSetting {
  double l1 = 1000.0;
  double l2 = 100.0;
};
const core::OptionTable<SoftSetting>& soft_setting_table();          // also planner.soft.<family>
const core::OptionTable<BaselineGains>& pid_table();                 // controller.pid
const core::OptionTable<BaselineGains>& geometric_table();           // controller.geometric
const core::OptionTable<BaselineGains>& lqr_table();                 // controller.lqr
const core::OptionTable<Scenario::Planner>& planner_table();           // planner (but options, soft)
const core::OptionTable<Scenario::Simulation>& simulation_table();     // simulation's scalars
const core::OptionTable<Scenario::Simulation>& noise_table();          // simulation.noise
const core::OptionTable<Scenario::Simulation>& plant_table();          // simulation.plant
const core::OptionTable<Scenario::Simulation>& grasp_table();          // simulation.grasp
const core::OptionTable<Scenario::Simulation::Online>& online_table();  // simulation.online
const core::EnumTable<SensorSettings::Model>& sensor_model_table();
const core::EnumTable<SensorSettings::Estimator>& estimator_table();
/// simulation.sensor: `model` first sets every other key to its preset (ideal: the
/// struct's defaults; odometry: odometry_preset()), then the keys given override it.
const core::OptionTable<SensorSettings>& sensor_table();

/// Reads a scenario file (throws core::ValidationError "<file>:<line>: <path>: <reason>").
Scenario load_scenario(const std::string& path);
/// The same from text; `name` stands in for the file in messages and is the default name.
Scenario load_scenario_from_string(const std::string& yaml, const std::string& name);

/// The resolved scenario as YAML that load_scenario_from_string reads back to the
/// same values (every default written out; inputs in the model's units; the model
/// section as it was read).  Throws ValidationError("model") for a scenario built
/// in code without model_yaml.
std::string scenario_yaml(const Scenario& scenario);

/// The canonical YAML of every input of the offline plan: the model (as read and as
/// resolved), horizon, initial, goal, cost, bounds, obstacles and planner sections of
/// scenario_yaml() -- everything but name, description, controller and simulation.
/// The plan cache's key is its hash.
std::string planning_yaml(const Scenario& scenario);

/// The offline problem: horizon knots - 1 intervals of dt, the initial state, the
/// cost with its reference, the bounds, terminal equality on the goal's groups and
/// the obstacles (on state group "p"), soft where planner.soft says so;
/// ocp.validate() has passed.  A ValidationError
/// from the OCP is rethrown located at the scenario field it concerns.
core::Ocp build_planning_ocp(const Scenario& scenario);

/// The online NMPC problem of the controller section (Sec. 5.4.3): N intervals
/// of ts, the thesis's cost (eq. 5.33: W_p on p, W_theta on Delta Theta, W_u on u,
/// terminal W_pN, W_thetaN) towards a set-point reference -- the goal where the
/// scenario has one, else the initial state -- with zero input reference, the
/// scenario's state and input bounds and its obstacles; no terminal equality.
/// The closed loop overwrites the references every step.
core::Ocp build_nmpc_ocp(const Scenario& scenario);

/// A deterministic initial guess on ocp's grid: vector groups move on a straight
/// line from the initial state to the goal (groups without goal stay at their
/// initial value), quaternions by slerp, angles linearly along the wrapped
/// difference, inputs zero.  Positions that the line puts inside an obstacle's
/// barrier are moved sideways onto the barrier surface (away from the center, or
/// for a line through the center towards the side with more room inside the
/// position bounds, +(line x e_z) on a tie), then every state is clamped into the
/// state bounds.  The guess is not dynamically consistent.
core::Trajectory initial_guess(const Scenario& scenario, const core::Ocp& ocp);

/// The folder of the shipped free-flyer scenarios (<data>/problems/freeflyer/scenarios, data_directory()).
std::string scenario_directory();
/// Every folder of shipped scenarios: the free-flyer's, then the other families'
/// (<data>/problems/models/scenarios); a name resolves in the first that has it.
std::vector<std::string> scenario_directories();
/// The stems of the shipped scenario files of every folder, sorted.
std::vector<std::string> shipped_scenarios();
/// An existing file -> itself; "step" or "step.yaml" -> the shipped file; otherwise a
/// ValidationError("scenario", ...) that lists the shipped names.
std::string resolve_scenario(const std::string& name_or_path);

}  // namespace ocplab::problems
