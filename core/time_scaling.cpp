#include "core/time_scaling.hpp"

#include <cmath>

#include "core/validation.hpp"

namespace ocplab::core {

TimeScaledModel::TimeScaledModel(std::shared_ptr<const Model> inner, double nominal_duration)
    : inner_(std::move(inner)), nx_(inner_->nx()), t0_(nominal_duration) {
  if (!(t0_ > 0.0) || !std::isfinite(t0_)) throw ValidationError("horizon", "the nominal duration must be > 0");
  if (nx_ + 1 > kMaxDimension) throw ValidationError("horizon.free_time", "the model's state is too large");
}

std::vector<StateGroup> TimeScaledModel::state_groups() const {
  std::vector<StateGroup> g = inner_->state_groups();
  g.push_back({"T", nx_, 1, GroupKind::vector});
  return g;
}

std::vector<std::string> TimeScaledModel::state_names() const {
  std::vector<std::string> n = inner_->state_names();
  n.push_back("T");
  return n;
}

void make_free_time(Ocp& ocp, double t_min, double t_max, double weight) {
  const auto* m = dynamic_cast<const TimeScaledModel*>(&ocp.model());
  if (m == nullptr) throw ValidationError("horizon.free_time", "the OCP's model is not time scaled");
  if (!(t_min > 0.0) || !std::isfinite(t_min)) throw ValidationError("horizon.free_time.min", "must be > 0");
  if (!(t_max > t_min) || !std::isfinite(t_max)) {
    throw ValidationError("horizon.free_time.max", "must be finite and > min");
  }
  if (!(weight >= 0.0) || !std::isfinite(weight)) throw ValidationError("horizon.free_time.weight", "must be >= 0");
  const int i = m->duration_index();
  ocp.set_initial_state_free(i, t_min, t_max);
  Eigen::VectorXd lo = ocp.state_lower(), hi = ocp.state_upper();
  lo[i] = t_min;
  hi[i] = t_max;
  ocp.set_state_bounds(lo, hi);
  auto r = std::make_shared<FreeTimeResidual>(ocp.nx(), ocp.nu(), i);
  ocp.add_terminal_cost(CostTerm{"free_time", std::move(r), Eigen::VectorXd::Constant(1, weight)});
}

std::optional<double> free_duration(const Ocp& ocp, const Trajectory& trajectory) {
  const auto* m = dynamic_cast<const TimeScaledModel*>(&ocp.model());
  if (m == nullptr || trajectory.x.rows() != ocp.nx() || trajectory.x.cols() < 1) return std::nullopt;
  return trajectory.x(m->duration_index(), 0);
}

void to_physical_time(const Ocp& ocp, Trajectory& trajectory) {
  const std::optional<double> t = free_duration(ocp, trajectory);
  if (!t) return;
  const int n = ocp.horizon();
  trajectory.t.resize(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) trajectory.t[static_cast<std::size_t>(k)] = *t * k / n;
}

}  // namespace ocplab::core
