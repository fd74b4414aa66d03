#include "core/ocp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/costs.hpp"
#include "core/validation.hpp"

namespace ocplab::core {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void require_size(const std::string& field, Eigen::Index got, int expected) {
  if (got != expected) {
    throw ValidationError(field, "must have " + std::to_string(expected) + " entries (got " + std::to_string(got) + ")");
  }
}

void require_ordered(const std::string& field, const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                     const std::vector<std::string>& names) {
  for (Eigen::Index i = 0; i < lower.size(); ++i) {
    if (std::isnan(lower[i]) || std::isnan(upper[i])) {
      throw ValidationError(field + "[" + names[static_cast<std::size_t>(i)] + "]", "must not be NaN");
    }
    if (lower[i] > upper[i]) {
      throw ValidationError(field + "[" + names[static_cast<std::size_t>(i)] + "]",
                            "lower bound " + format_number(lower[i]) + " exceeds upper bound " +
                                format_number(upper[i]));
    }
  }
}

}  // namespace

Ocp::Ocp(std::shared_ptr<const Model> model, std::vector<double> parameters, int horizon, double dt)
    : model_(std::move(model)) {
  if (!model_) throw ValidationError("model", "must not be null");
  if (horizon < 1) throw ValidationError("horizon", "must be at least 1 (got " + std::to_string(horizon) + ")");
  require_positive("dt", dt);
  set_parameters(std::move(parameters));
  dt_.assign(static_cast<std::size_t>(horizon), dt);
  x0_ = Eigen::VectorXd::Zero(nx());
  for (int o : model_->quaternion_offsets()) x0_[o] = 1.0;
  references_ = Eigen::MatrixXd::Zero(nx() + nu(), horizon + 1);
  for (int o : model_->quaternion_offsets()) references_.row(o).setOnes();
  x_lower_ = Eigen::VectorXd::Constant(nx(), -kInf);
  x_upper_ = Eigen::VectorXd::Constant(nx(), kInf);
  u_lower_ = Eigen::VectorXd::Constant(nu(), -kInf);
  u_upper_ = Eigen::VectorXd::Constant(nu(), kInf);
}

void Ocp::set_parameters(std::vector<double> parameters) {
  model_->validate_parameters(parameters);
  parameters_ = std::move(parameters);
}

void Ocp::set_time_steps(std::vector<double> dt) {
  require_size("time_steps", static_cast<Eigen::Index>(dt.size()), horizon());
  for (std::size_t k = 0; k < dt.size(); ++k) require_positive("time_steps[" + std::to_string(k) + "]", dt[k]);
  dt_ = std::move(dt);
  write_obstacle_data();
}

double Ocp::time_at(int k) const {
  double t = 0.0;
  for (int i = 0; i < k; ++i) t += dt_[static_cast<std::size_t>(i)];
  return t;
}

void Ocp::set_initial_state_free(int i, double lower, double upper) {
  if (i < 0 || i >= nx()) throw ValidationError("initial_state", "free component " + std::to_string(i) + " out of range");
  if (!std::isfinite(lower) || !std::isfinite(upper) || !(lower <= upper)) {
    throw ValidationError("initial_state", "free component " + std::to_string(i) + ": bounds must be finite and ordered");
  }
  for (auto& [j, range] : x0_free_) {
    if (j == i) {
      range = {lower, upper};
      return;
    }
  }
  x0_free_.push_back({i, {lower, upper}});
}

std::pair<double, double> Ocp::initial_state_range(int i) const {
  for (const auto& [j, range] : x0_free_)
    if (j == i) return range;
  return {x0_[i], x0_[i]};
}

void Ocp::set_initial_state(const Eigen::VectorXd& x0) {
  require_size("initial_state", x0.size(), nx());
  require_finite("initial_state", x0);
  x0_ = x0;
}

void Ocp::set_state_reference(const Eigen::VectorXd& x_ref) {
  for (int k = 0; k <= horizon(); ++k) set_state_reference(k, x_ref);
}

void Ocp::set_state_reference(int k, const Eigen::VectorXd& x_ref) {
  require_size("state_reference", x_ref.size(), nx());
  if (k < 0 || k > horizon()) throw ValidationError("state_reference", "stage " + std::to_string(k) + " outside 0..N");
  // The field name is built only on failure: the controller calls this every step.
  if (!x_ref.allFinite()) require_finite("state_reference[" + std::to_string(k) + "]", x_ref);
  references_.col(k).head(nx()) = x_ref;
}

void Ocp::set_input_reference(const Eigen::VectorXd& u_ref) {
  for (int k = 0; k < horizon(); ++k) set_input_reference(k, u_ref);
}

void Ocp::set_input_reference(int k, const Eigen::VectorXd& u_ref) {
  require_size("input_reference", u_ref.size(), nu());
  if (k < 0 || k > horizon()) throw ValidationError("input_reference", "stage " + std::to_string(k) + " outside 0..N");
  if (!u_ref.allFinite()) require_finite("input_reference[" + std::to_string(k) + "]", u_ref);
  if (k < horizon()) references_.col(k).segment(nx(), nu()) = u_ref;
}

std::span<const double> Ocp::stage_data(int k) const {
  return {references_.col(k).data(), static_cast<std::size_t>(references_.rows())};
}

Eigen::VectorXd Ocp::state_reference(int k) const { return references_.col(k).head(nx()); }
Eigen::VectorXd Ocp::input_reference(int k) const { return references_.col(k).segment(nx(), nu()); }

void Ocp::check_cost(const CostTerm& term, const std::string& where) const {
  if (!term.residual) throw ValidationError(where + ".residual", "must not be null");
  if (term.residual->nx() != nx() || term.residual->nu() != nu()) {
    throw ValidationError(where + ".residual", "dimensions do not match the model");
  }
  require_size(where + ".weights", term.weights.size(), term.residual->size());
  for (Eigen::Index i = 0; i < term.weights.size(); ++i) {
    require_nonnegative(where + ".weights[" + std::to_string(i) + "]", term.weights[i]);
  }
}

void Ocp::add_stage_cost(CostTerm term) {
  check_cost(term, "stage_costs[" + std::to_string(stage_costs_.size()) + "]");
  stage_costs_.push_back(std::move(term));
}

void Ocp::add_terminal_cost(CostTerm term) {
  check_cost(term, "terminal_costs[" + std::to_string(terminal_costs_.size()) + "]");
  terminal_costs_.push_back(std::move(term));
}

void Ocp::set_state_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  require_size("bounds.x.lower", lower.size(), nx());
  require_size("bounds.x.upper", upper.size(), nx());
  require_ordered("bounds.x", lower, upper, model_->state_names());
  x_lower_ = lower;
  x_upper_ = upper;
}

void Ocp::set_input_bounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper) {
  require_size("bounds.u.lower", lower.size(), nu());
  require_size("bounds.u.upper", upper.size(), nu());
  require_ordered("bounds.u", lower, upper, model_->input_names());
  u_lower_ = lower;
  u_upper_ = upper;
}

void Ocp::set_goal(const Eigen::VectorXd& goal, const std::vector<bool>& mask) {
  require_size("goal", goal.size(), nx());
  require_size("goal.mask", static_cast<Eigen::Index>(mask.size()), nx());
  require_finite("goal", goal);
  goal_ = goal;
  goal_mask_ = mask;
}

void Ocp::clear_goal() {
  goal_.resize(0);
  goal_mask_.clear();
}

void Ocp::add_path_constraint(PathConstraint constraint) {
  const std::string where = "path_constraints[" + std::to_string(constraints_.size()) + "]";
  if (!constraint.function) throw ValidationError(where + ".function", "must not be null");
  if (constraint.function->nx() != nx() || constraint.function->nu() != nu()) {
    throw ValidationError(where + ".function", "dimensions do not match the model");
  }
  constraints_.push_back(std::move(constraint));
}

namespace {
void require_penalty(const std::string& where, const SoftPenalty& p) {
  require_nonnegative(where + ".l1", p.l1);  // finite too
  require_nonnegative(where + ".l2", p.l2);
}
}  // namespace

void Ocp::set_state_bounds_soft(std::optional<SoftPenalty> penalty) {
  if (penalty) require_penalty("state_bounds.soft", *penalty);
  x_soft_ = penalty;
}

bool Ocp::has_soft_constraints() const {
  return x_soft_.has_value() ||
         std::any_of(constraints_.begin(), constraints_.end(), [](const PathConstraint& c) { return c.soft.has_value(); });
}

void Ocp::add_obstacle(const SphereObstacle& obstacle, const std::string& position_group,
                       std::optional<SoftPenalty> soft) {
  const std::string where = "obstacles[" + std::to_string(obstacles_.size()) + "]";
  if (soft) require_penalty(where + ".soft", *soft);
  require_finite(where + ".center", obstacle.center);
  require_positive(where + ".radius", obstacle.radius);
  require_nonnegative(where + ".margin", obstacle.margin);
  require_nonnegative(where + ".clearance", obstacle.clearance);
  const int offset = model_->group(position_group).offset;
  if (position_offset_ >= 0 && offset != position_offset_) {
    throw ValidationError(where, "all obstacles must constrain the same position group");
  }
  position_offset_ = offset;
  position_dim_ = model_->group(position_group).size;
  require_finite(where + ".velocity", obstacle.velocity);
  for (std::size_t i = 0; i < obstacle.path.size(); ++i) {
    const std::string at = where + ".path[" + std::to_string(i) + "]";
    require_finite(at + ".center", obstacle.path[i].center);
    if (!std::isfinite(obstacle.path[i].t) || (i > 0 && !(obstacle.path[i].t > obstacle.path[i - 1].t))) {
      throw ValidationError(at + ".t", "must be finite and increase along the path");
    }
  }
  if (std::isnan(obstacle.from) || std::isnan(obstacle.until) || !(obstacle.from < obstacle.until)) {
    throw ValidationError(where + ".until", "must be later than from");
  }
  int data_row = -1;
  if (obstacle.time_varying()) {
    // Four stage-data rows: the center at the stage's time and whether it exists then.
    data_row = static_cast<int>(references_.rows());
    references_.conservativeResize(data_row + 4, Eigen::NoChange);
    references_.bottomRows(4).setZero();
    ++moving_obstacles_;
  }
  auto g = std::make_shared<SphereObstacleConstraint>(*model_, position_group, obstacle, data_row);
  constraints_.push_back(PathConstraint{"obstacle" + std::to_string(obstacles_.size()), std::move(g),
                                        StageRange{false, true, true}, soft});
  obstacles_.push_back(obstacle);
  obstacle_soft_.push_back(soft.has_value());
  obstacle_data_.push_back(data_row);
  if (data_row >= 0) write_obstacle_data();
}

void Ocp::set_time_origin(double t0) {
  if (!std::isfinite(t0)) throw ValidationError("time_origin", "must be finite");
  t0_ = t0;
  write_obstacle_data();
}

void Ocp::write_obstacle_data() {
  if (moving_obstacles_ == 0) return;
  double t = t0_;
  for (int k = 0; k <= horizon(); ++k) {
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      const int row = obstacle_data_[i];
      if (row < 0) continue;
      const Eigen::Vector3d c = obstacles_[i].center_at(t);
      for (int j = 0; j < 3; ++j) references_(row + j, k) = c[j];
      references_(row + 3, k) = obstacles_[i].active_at(t) ? 1.0 : 0.0;
    }
    if (k < horizon()) t += dt_[static_cast<std::size_t>(k)];
  }
}

bool SphereObstacle::time_varying() const {
  return !path.empty() || velocity.squaredNorm() > 0.0 || std::isfinite(from) || std::isfinite(until);
}

Eigen::Vector3d SphereObstacle::center_at(double t) const {
  if (path.empty()) return center + t * velocity;
  if (t <= path.front().t) return path.front().center;
  for (std::size_t i = 1; i < path.size(); ++i) {
    if (t < path[i].t) {
      const double a = (t - path[i - 1].t) / (path[i].t - path[i - 1].t);
      return path[i - 1].center + a * (path[i].center - path[i - 1].center);
    }
  }
  return path.back().center;
}

void Ocp::validate() const {
  model_->validate_parameters(parameters_);
  require_finite("initial_state", x0_);
  for (const StateGroup& g : model_->state_groups()) {
    if (g.kind == GroupKind::quaternion) {
      require_unit_quaternion("initial_state." + g.name, x0_.segment<4>(g.offset), 1e-6);
    }
  }
  const auto names = model_->state_names();
  if (has_goal()) {
    for (int i = 0; i < nx(); ++i) {
      if (goal_mask_[static_cast<std::size_t>(i)] && (goal_[i] < x_lower_[i] || goal_[i] > x_upper_[i])) {
        throw ValidationError("goal[" + names[static_cast<std::size_t>(i)] + "]",
                              "value " + format_number(goal_[i]) + " is outside the state bounds [" +
                                  format_number(x_lower_[i]) + ", " + format_number(x_upper_[i]) + "]");
      }
    }
  }
  const double t_end = t0_ + time_at(horizon());
  for (std::size_t i = 0; i < obstacles_.size(); ++i) {
    const double d = clearance_to(obstacles_[i], x0_, t0_);
    if (d < 0.0 && !obstacle_soft_[i]) {
      throw ValidationError("obstacles[" + std::to_string(i) + "]",
                            "the initial position is inside the safety barrier (" + format_number(-d) + " m deep)");
    }
    bool goal_fixes_position = has_goal();
    for (int k = 0; k < position_dim_ && goal_fixes_position; ++k) {
      goal_fixes_position = goal_mask_[static_cast<std::size_t>(position_offset_ + k)];
    }
    if (goal_fixes_position && clearance_to(obstacles_[i], goal_, t_end) < 0.0) {
      throw ValidationError("obstacles[" + std::to_string(i) + "]", obstacles_[i].time_varying()
                                                                      ? "the goal position is inside the safety barrier at the horizon's end"
                                                                      : "the goal position is inside the safety barrier");
    }
  }
}

double Ocp::clearance_to(const SphereObstacle& o, const Eigen::Ref<const Eigen::VectorXd>& x, double t) const {
  if (!o.active_at(t)) return kInf;
  const Eigen::Vector3d c = o.center_at(t);
  // (by coefficient: a dynamic head() of a 3-vector trips GCC 12's -Warray-bounds under AVX)
  double d2 = 0.0;
  for (int i = 0; i < position_dim_; ++i) d2 += (x[position_offset_ + i] - c[i]) * (x[position_offset_ + i] - c[i]);
  return std::sqrt(d2) - o.barrier_radius();
}

double Ocp::cost(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const {
  double total = 0.0;
  Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu());
  auto add_terms = [&](const std::vector<CostTerm>& terms, int k, const Eigen::Ref<const Eigen::VectorXd>& uk) {
    for (const CostTerm& t : terms) {
      Eigen::VectorXd r(t.residual->size());
      t.residual->evaluate(x.col(k), uk, stage_data(k), r);
      total += r.dot(t.weights.cwiseProduct(r));
    }
  };
  for (int k = 0; k < horizon(); ++k) add_terms(stage_costs_, k, u.col(k));
  add_terms(terminal_costs_, horizon(), zero_u);
  return total;
}

template <class Visit>
void Ocp::visit_constraints(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u, Visit&& visit) const {
  const int n = horizon();
  const SoftPenalty* x_soft = x_soft_ ? &*x_soft_ : nullptr;
  for (int k = 1; k <= n; ++k) {
    for (int i = 0; i < nx(); ++i) {
      // A goal component of x_N is held by the goal (hard), not by the soft bounds.
      const bool goal = k == n && has_goal() && goal_mask_[static_cast<std::size_t>(i)];
      const SoftPenalty* price = goal ? nullptr : x_soft;
      if (std::isfinite(x_lower_[i])) visit(x_lower_[i] - x(i, k), price);
      if (std::isfinite(x_upper_[i])) visit(x(i, k) - x_upper_[i], price);
    }
  }
  for (int k = 0; k < n; ++k) {
    visit((u_lower_ - u.col(k)).cwiseMax(u.col(k) - u_upper_).maxCoeff(), nullptr);
  }
  if (has_goal()) {
    for (int i = 0; i < nx(); ++i) {
      if (goal_mask_[static_cast<std::size_t>(i)]) visit(std::abs(x(i, n) - goal_[i]), nullptr);
    }
  }
  const Eigen::VectorXd zero_u = Eigen::VectorXd::Zero(nu());
  for (const PathConstraint& c : constraints_) {
    Eigen::VectorXd g(c.function->size());
    const SoftPenalty* price = c.soft ? &*c.soft : nullptr;
    for (int k = 0; k <= n; ++k) {
      if (!c.stages.contains(k, n)) continue;
      c.function->evaluate(x.col(k), k < n ? Eigen::VectorXd(u.col(k)) : zero_u, stage_data(k), g);
      for (Eigen::Index i = 0; i < g.size(); ++i) visit(g[i], price);
    }
  }
}

double Ocp::constraint_violation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const {
  double worst = 0.0;
  visit_constraints(x, u, [&](double v, const SoftPenalty*) { worst = std::max(worst, v); });
  return std::max(worst, 0.0);
}

double Ocp::hard_constraint_violation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const {
  double worst = 0.0;
  visit_constraints(x, u, [&](double v, const SoftPenalty* soft) {
    if (soft == nullptr) worst = std::max(worst, v);
  });
  return std::max(worst, 0.0);
}

Ocp::SoftViolation Ocp::soft_violation(const Eigen::MatrixXd& x, const Eigen::MatrixXd& u) const {
  SoftViolation out;
  if (!has_soft_constraints()) return out;
  visit_constraints(x, u, [&](double v, const SoftPenalty* soft) {
    if (soft == nullptr || !(v > 0.0)) return;
    out.max = std::max(out.max, v);
    out.penalty += soft->l1 * v + 0.5 * soft->l2 * v * v;
  });
  return out;
}

double Ocp::min_obstacle_clearance(const Eigen::MatrixXd& x) const {
  double best = kInf;
  double t = t0_;
  for (Eigen::Index k = 0; k < x.cols(); ++k) {
    for (const SphereObstacle& o : obstacles_) best = std::min(best, clearance_to(o, x.col(k), t));
    if (k < horizon()) t += dt_[static_cast<std::size_t>(k)];
  }
  return best;
}

}  // namespace ocplab::core
