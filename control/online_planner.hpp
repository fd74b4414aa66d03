#pragma once
// Online planning (simulation.reference: online; the thesis's future work, Sec. 7.2):
// a slow planner re-plans the scenario's problem from the measured state over a
// long, coarse horizon while the fast NMPC tracks the latest finished plan.
//
// A re-plan started at simulated time t_s from the measured state x(t_s) solves the
// scenario's planning OCP with
//   - the initial state x(t_s) and the scenario's goal, cost, bounds and planner options;
//   - the grid from t_s to max(T, t_s + min_horizon_s) in intervals of about dt,
//     T = (knots - 1) horizon.dt the scenario's arrival time (a shrinking horizon
//     that keeps the offline problem's arrival, never shorter than min_horizon_s);
//   - the obstacles where they are at t_s, frozen (obstacles: snapshot, what a
//     planner without a motion model knows) or moving as they will (predicted);
//   - as its guess the plan in use, resampled on the new grid.
//
// Threaded mode (the default): the solve runs in its own thread while the loop goes
// on.  The simulation runs faster than real time, so the plan's measured wall time L
// is taken as its latency in simulated time: the plan is used from the first tick at
// or after t_s + L.  To know whether it is ready by a tick, the loop waits at that
// tick at most until the solve has run (t - t_s) of wall time: while a plan is in
// flight the simulation keeps real time, and the controllers' feedback is never
// delayed in simulated time.  A plan longer than timeout_s is discarded (late), a
// failed one too; the previous plan stays in use either way.
//
// Synchronous mode (deterministic, for tests): the plan is solved in the loop's
// thread at its trigger tick and used from latency_s later.
#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "backends/solver.hpp"
#include "core/ocp.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {

/// What happened to one re-plan.
struct OnlinePlanRecord {
  int id = 0;                 // 0 = the first plan (before the flight)
  double t_start = 0.0;       // simulated time it started from [s]
  double t_available = 0.0;   // from when it could be used (t_start + latency) [s]
  double latency_s = 0.0;     // its solve's wall time (synchronous: latency_s) [s]
  double t_used = -1.0;       // the tick it was taken up (< 0: not used)
  std::string trigger;        // start | period | deviation | obstacle
  std::string outcome;        // used | failed | late | superseded (the run ended first)
  std::string status;         // the solver's status
  int iterations = 0;
  double cost = 0.0;
  double c_max = 0.0;
  int knots = 0;
};

/// The plan in use at one tick (one per loop record of an online phase).
struct OnlineTick {
  int plan = -1;           // its id
  double plan_age_s = 0.0;  // t - its t_start
  bool in_flight = false;   // a re-plan was running
  const char* event = "";   // started | used | failed | late at this tick, "" otherwise
};

class OnlinePlanner {
 public:
  /// `scenario` has reference online (its simulation.online settings).
  explicit OnlinePlanner(problems::Scenario scenario);
  ~OnlinePlanner();
  OnlinePlanner(const OnlinePlanner&) = delete;
  OnlinePlanner& operator=(const OnlinePlanner&) = delete;

  /// The scenario of a re-plan from (t, x) (grid, initial state, obstacles as above).
  [[nodiscard]] problems::Scenario request(double t, const Eigen::VectorXd& x) const;

  /// The first plan, synchronously; its trajectory's times are absolute.  A failed
  /// first plan is returned as such (the experiment stops with its status).
  backends::OcpResult first_plan(double t, const Eigen::VectorXd& x);

  /// After a tick at simulated time t with the measured state x: collects a finished
  /// re-plan (returns it when it is to be used now), then starts one if a trigger fires.
  /// `tick` says what happened.
  std::optional<core::Trajectory> update(double t, const Eigen::VectorXd& x, OnlineTick& tick);

  /// Stops an in-flight re-plan (at its solver's next iteration) and waits for it.
  void stop();

  [[nodiscard]] const std::vector<OnlinePlanRecord>& plans() const { return plans_; }
  [[nodiscard]] const problems::Scenario::Simulation::Online& settings() const { return scenario_.simulation.online; }

 private:
  struct Solved {
    backends::OcpResult result;
    double wall_s = 0.0;
  };
  Solved solve(const problems::Scenario& request, const core::Trajectory& guess, double t0) const;
  /// The trigger that fires at (t, x), or "".
  [[nodiscard]] std::string trigger(double t, const Eigen::VectorXd& x) const;
  void start(double t, const Eigen::VectorXd& x, const std::string& why);
  /// The finished in-flight plan, if it is available by t (threaded: waits as described).
  std::optional<Solved> collect(double t);
  void finish(Solved solved, double t, OnlineTick& tick, std::optional<core::Trajectory>& use);
  [[nodiscard]] double timeout() const;

  problems::Scenario scenario_;
  double arrival_ = 0.0;                  // T: the scenario's (knots - 1) dt [s]
  std::vector<OnlinePlanRecord> plans_;
  core::Trajectory current_;              // the plan in use (absolute times)
  int current_id_ = -1;
  std::vector<core::SphereObstacle> snapshot_;  // the obstacles as the newest plan saw them
  // The re-plan in flight.
  bool in_flight_ = false;
  std::vector<core::SphereObstacle> pending_snapshot_;
  std::chrono::steady_clock::time_point wall_start_{};
  double missed_s_ = 0.0;  // the wall time since wall_start_ at which collect() last found it not ready
  std::future<Solved> future_;
  std::optional<Solved> finished_;
  std::atomic<bool> stop_{false};
};

}  // namespace ocplab::control
