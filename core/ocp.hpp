#pragma once
// The optimal control problem, written once and consumed by every transcription
// and backend:
//
//   minimize  sum_{k=0}^{N-1} sum_terms r(x_k, u_k; ref_k)^T W r(...)
//                + sum_terminal r(x_N, 0; ref_N)^T W r(...)
//   subject to x_0 = initial state,  x_{k+1} = Phi_k(x_k, u_k)  (the model over dt_k),
//              state bounds (k = 1..N), input bounds (k = 0..N-1),
//              goal x_N[i] = goal[i] for the masked components,
//              g(x_k, u_k; ref_k) <= 0 for every path constraint at its stages
//              (sphere obstacles are such constraints).
//
// Stage functions (cost residuals, constraints) are VectorFunctions of (x, u)
// whose data are the stage's references [x_ref_k (nx); u_ref_k (nu)]; at the
// terminal stage u is the zero vector and u_ref_k is zero.  Horizon, time steps,
// references and parameters are runtime values; changing the parameters (a
// model switch) rebuilds nothing.
#include <Eigen/Core>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "core/model.hpp"

namespace ocplab::core {

struct CostTerm {
  std::string name;
  std::shared_ptr<const VectorFunction> residual;
  Eigen::VectorXd weights;  // diagonal of W (size = residual->size()), all >= 0
};

/// Where a path constraint is imposed.
struct StageRange {
  bool initial = false;   // k = 0 (usually fixed by the initial state, so off)
  bool path = true;       // k = 1 .. N-1
  bool terminal = true;   // k = N (evaluated with u = 0)
  [[nodiscard]] bool contains(int k, int horizon) const {
    return k == 0 ? initial : (k == horizon ? terminal : path);
  }
};

/// The exact-penalty price of a soft constraint's violation v >= 0:
/// l1 v + l2/2 v^2 (an L1 weight above the constraint's multiplier keeps the
/// constraint exact whenever it can be met).  Both finite and >= 0.
struct SoftPenalty {
  double l1 = 0.0;
  double l2 = 0.0;
  bool operator==(const SoftPenalty&) const = default;
};

struct PathConstraint {
  std::string name;
  std::shared_ptr<const VectorFunction> function;  // g(x, u; ref) <= 0, componentwise
  StageRange stages;
  /// Soft (priced) instead of hard; honoured by the backends that say so
  /// (OcpSolver::handles_soft_constraints), refused by the others.
  std::optional<SoftPenalty> soft{};
};

/// Sphere obstacle with the eq. 6.12 barrier (sign corrected):
/// ||p - center||^2 >= (radius + margin + clearance)^2.
/// A moving obstacle (issue 17) follows `velocity` from `center` at t = 0, or a
/// `path` of waypoints (center linear in time between them, held before the first
/// and after the last); it exists while from <= t < until.  A static obstacle has
/// none of these, and its constraint reads no stage data.
struct ObstacleWaypoint {
  double t = 0.0;                                   // [s]
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  // [m]
};
struct SphereObstacle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;     // the obstacle [m]
  double margin = 0.0;     // safety margin [m]
  double clearance = 0.0;  // radius of the sphere enclosing the vehicle [m]
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();  // [m/s] (without a path)
  std::vector<ObstacleWaypoint> path;                  // times increasing; overrides center and velocity
  double from = -std::numeric_limits<double>::infinity();
  double until = std::numeric_limits<double>::infinity();
  /// A static obstacle.
  static SphereObstacle fixed(const Eigen::Vector3d& center, double radius, double margin, double clearance) {
    SphereObstacle o;
    o.center = center;
    o.radius = radius;
    o.margin = margin;
    o.clearance = clearance;
    return o;
  }
  [[nodiscard]] double barrier_radius() const { return radius + margin + clearance; }
  /// Whether the center or the existence depends on time.
  [[nodiscard]] bool time_varying() const;
  [[nodiscard]] Eigen::Vector3d center_at(double t) const;
  [[nodiscard]] bool active_at(double t) const { return t >= from && t < until; }
};

class Ocp {
 public:
  /// N intervals of dt each; the initial state is zero, bounds infinite, no costs.
  Ocp(std::shared_ptr<const Model> model, std::vector<double> parameters, int horizon, double dt);

  [[nodiscard]] const Model& model() const { return *model_; }
  [[nodiscard]] std::shared_ptr<const Model> model_ptr() const { return model_; }
  [[nodiscard]] int nx() const { return model_->nx(); }
  [[nodiscard]] int nu() const { return model_->nu(); }
  [[nodiscard]] std::span<const double> parameters() const { return parameters_; }
  void set_parameters(std::vector<double> parameters);

  // Grid.
  [[nodiscard]] int horizon() const { return static_cast<int>(dt_.size()); }
  [[nodiscard]] const std::vector<double>& time_steps() const { return dt_; }
  void set_time_steps(std::vector<double> dt);  // keeps the horizon (size must equal N)
  [[nodiscard]] double time_at(int k) const;    // t_k = sum of the first k steps

  // Initial state.
  void set_initial_state(const Eigen::VectorXd& x0);
  [[nodiscard]] const Eigen::VectorXd& initial_state() const { return x0_; }
  /// Leaves component i of x_0 free in [lower, upper] (a decision variable; its
  /// initial_state() value is then only the guess), e.g. the duration of a free-time
  /// problem (core/time_scaling.hpp).  Transcriptions with x_0 among their variables
  /// (multiple shooting, collocation) honour it, and altro optimizes it in its backward
  /// pass; the other backends refuse such an OCP.
  void set_initial_state_free(int i, double lower, double upper);
  [[nodiscard]] bool has_free_initial_state() const { return !x0_free_.empty(); }
  /// The bounds of x_0's component i: [x0_i, x0_i], or its free range.
  [[nodiscard]] std::pair<double, double> initial_state_range(int i) const;

  // References: column k of the (nx + nu) x (N + 1) matrix is the data of stage k
  // (followed by 4 rows per moving obstacle: its center and 1/0 for its existence).
  void set_state_reference(const Eigen::VectorXd& x_ref);          // every stage
  void set_state_reference(int k, const Eigen::VectorXd& x_ref);
  void set_input_reference(const Eigen::VectorXd& u_ref);          // stages 0..N-1
  void set_input_reference(int k, const Eigen::VectorXd& u_ref);
  [[nodiscard]] std::span<const double> stage_data(int k) const;
  [[nodiscard]] Eigen::VectorXd state_reference(int k) const;
  [[nodiscard]] Eigen::VectorXd input_reference(int k) const;

  // Costs.
  void add_stage_cost(CostTerm term);
  void add_terminal_cost(CostTerm term);
  [[nodiscard]] const std::vector<CostTerm>& stage_costs() const { return stage_costs_; }
  [[nodiscard]] const std::vector<CostTerm>& terminal_costs() const { return terminal_costs_; }

  // Bounds (infinite = unbounded).  State bounds apply at k = 1..N, input bounds at k = 0..N-1.
  void set_state_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
  /// Every finite state bound soft with this price (nullopt: hard, the default).
  void set_state_bounds_soft(std::optional<SoftPenalty> penalty);
  [[nodiscard]] const std::optional<SoftPenalty>& state_bounds_soft() const { return x_soft_; }
  /// Any soft path constraint or soft state bounds.
  [[nodiscard]] bool has_soft_constraints() const;
  void set_input_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper);
  [[nodiscard]] const Eigen::VectorXd& state_lower() const { return x_lower_; }
  [[nodiscard]] const Eigen::VectorXd& state_upper() const { return x_upper_; }
  [[nodiscard]] const Eigen::VectorXd& input_lower() const { return u_lower_; }
  [[nodiscard]] const Eigen::VectorXd& input_upper() const { return u_upper_; }

  // Goal: x_N[i] = goal[i] where mask[i].
  void set_goal(const Eigen::VectorXd& goal, const std::vector<bool>& mask);
  void set_goal(const Eigen::VectorXd& goal) { set_goal(goal, std::vector<bool>(nx(), true)); }
  void clear_goal();
  [[nodiscard]] bool has_goal() const { return !goal_mask_.empty(); }
  [[nodiscard]] const Eigen::VectorXd& goal() const { return goal_; }
  [[nodiscard]] const std::vector<bool>& goal_mask() const { return goal_mask_; }

  // Nonlinear inequality constraints g <= 0.
  void add_path_constraint(PathConstraint constraint);
  [[nodiscard]] const std::vector<PathConstraint>& path_constraints() const { return constraints_; }
  /// Adds a sphere obstacle on the state group `position_group` (a 2- or 3-D
  /// vector group) as a path constraint at k = 1..N, and records it for
  /// clearance reporting.
  /// A soft obstacle may hold the initial position inside its barrier (the
  /// controller is to steer out of it); a hard one may not.
  void add_obstacle(const SphereObstacle& obstacle, const std::string& position_group,
                    std::optional<SoftPenalty> soft = std::nullopt);
  [[nodiscard]] const std::vector<SphereObstacle>& obstacles() const { return obstacles_; }
  [[nodiscard]] int position_offset() const { return position_offset_; }
  /// The absolute time of stage 0 [s] (default 0): a moving obstacle is imposed at
  /// stage k where it is at time_origin() + time_at(k).  Its center and existence are
  /// stage data (rows after [x_ref; u_ref]), rewritten here without allocating (the
  /// controller calls it every step).
  void set_time_origin(double t0);
  [[nodiscard]] double time_origin() const { return t0_; }
  [[nodiscard]] bool has_moving_obstacles() const { return moving_obstacles_ > 0; }

  /// Consistency checks (throws ValidationError naming the field): bounds ordered,
  /// initial state finite, its quaternions unit and inside the bounds' and
  /// obstacles' admissible set, goal inside the bounds, parameters valid.
  void validate() const;

  /// Total cost of a trajectory: x is nx x (N+1), u is nu x N.
  [[nodiscard]] double cost(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const;
  /// Largest violation of bounds, goal and path constraints (not of the dynamics),
  /// soft ones included.
  [[nodiscard]] double constraint_violation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const;
  /// The same over the hard constraints only (a planner's c_max with soft constraints).
  [[nodiscard]] double hard_constraint_violation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const;
  /// The soft constraints' violations at the knots of a trajectory: their largest one
  /// (the accepted violation; 0 without soft constraints) and their exact-penalty price
  /// sum l1 v + l2/2 v^2 over every soft component, stage and (state bounds) side.
  struct SoftViolation {
    double max = 0.0;
    double penalty = 0.0;
  };
  [[nodiscard]] SoftViolation soft_violation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const;
  /// Smallest distance from the position to any obstacle's barrier surface over
  /// the trajectory (negative = inside); +inf without obstacles.  Column k is at
  /// time_origin() + time_at(k) (the last stage's time beyond N).
  [[nodiscard]] double min_obstacle_clearance(const Eigen::MatrixXd& x) const;

 private:
  void check_cost(const CostTerm& term, const std::string& where) const;
  /// Visits every constraint side at the knots: visit(violation >= 0 or negative slack
  /// margin, the side's soft price or nullptr).
  template <class Visit>
  void visit_constraints(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u, Visit&& visit) const;
  /// Distance from x's position to the obstacle's barrier surface (negative = inside),
  /// at time t (+inf while the obstacle does not exist).
  [[nodiscard]] double clearance_to(const SphereObstacle& o, const Eigen::Ref<const Eigen::VectorXd>& x,
                                    double t) const;
  /// Writes the moving obstacles' stage data for the current time origin and grid.
  void write_obstacle_data();

  std::shared_ptr<const Model> model_;
  std::vector<double> parameters_;
  std::vector<double> dt_;
  Eigen::VectorXd x0_;
  std::vector<std::pair<int, std::pair<double, double>>> x0_free_;  // (component, [lower, upper])
  Eigen::MatrixXd references_;
  std::vector<CostTerm> stage_costs_;
  std::vector<CostTerm> terminal_costs_;
  Eigen::VectorXd x_lower_, x_upper_, u_lower_, u_upper_;
  Eigen::VectorXd goal_;
  std::vector<bool> goal_mask_;
  std::vector<PathConstraint> constraints_;
  std::vector<SphereObstacle> obstacles_;
  std::vector<bool> obstacle_soft_;
  std::vector<int> obstacle_data_;  // per obstacle: its first stage-data row (-1: static)
  int moving_obstacles_ = 0;
  double t0_ = 0.0;
  std::optional<SoftPenalty> x_soft_;
  int position_offset_ = -1;
  int position_dim_ = 0;
};

/// The state and input trajectories of an OCP solution (or a guess):
/// x is nx x (N+1), u is nu x N, t has N+1 entries.
struct Trajectory {
  std::vector<double> t;
  Eigen::MatrixXd x;
  Eigen::MatrixXd u;
};

}  // namespace ocplab::core
