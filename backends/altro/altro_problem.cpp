#include "backends/altro/altro_problem.hpp"

#include <algorithm>
#include <cmath>

#include "core/validation.hpp"

namespace ocplab::backends::altro {
namespace {
std::size_t idx(int k) { return static_cast<std::size_t>(k); }
}  // namespace

std::string AltroProblem::unsupported(const core::Ocp& ocp) {
  const core::TangentSpace t(ocp.model());
  for (int i = 0; i < ocp.nx(); ++i) {
    if (t.is_quaternion_component(i) && (std::isfinite(ocp.state_lower()[i]) || std::isfinite(ocp.state_upper()[i])))
      return "bounds on quaternion component " + ocp.model().state_names()[idx(i)] + " are not supported by altro";
    const auto [lo, hi] = ocp.initial_state_range(i);
    if (lo < hi && t.is_quaternion_component(i))
      return "a free initial quaternion component (" + ocp.model().state_names()[idx(i)] + ") is not supported by altro";
  }
  if (ocp.has_goal()) {
    // A partial goal on a quaternion has no tangent-space form.
    for (const core::StateGroup& g : ocp.model().state_groups()) {
      if (g.kind != core::GroupKind::quaternion) continue;
      int set = 0;
      for (int i = 0; i < g.size; ++i) set += ocp.goal_mask()[idx(g.offset + i)] ? 1 : 0;
      if (set != 0 && set != g.size) return "a goal on part of quaternion " + g.name + " is not supported by altro";
    }
  }
  return "";
}

AltroProblem::AltroProblem(const core::Ocp& ocp)
    : ocp_(ocp),
      tangent_(ocp.model()),
      terms_(ocp),
      n_(ocp.horizon()),
      nx_(ocp.nx()),
      ndx_(tangent_.ndx()),
      nu_(ocp.nu()) {
  if (const std::string why = unsupported(ocp); !why.empty()) throw core::ValidationError("altro", why);
  general_rows_.assign(idx(n_ + 1), 0);
  for (int k = 0; k <= n_; ++k)
    for (const core::PathConstraint& c : ocp.path_constraints())
      if (c.stages.contains(k, n_)) general_rows_[idx(k)] += c.function->size();
  general_rows_[idx(n_)] += terms_.goal_rows();
  max_general_rows_ = *std::max_element(general_rows_.begin(), general_rows_.end());
  for (int i = 0; i < nx_; ++i) {
    const auto [lo, hi] = ocp.initial_state_range(i);
    if (lo < hi) free_initial_.push_back({i, tangent_.tangent_index(i), lo, hi});
  }
  build_boxes();
}

void AltroProblem::initial_state(const Eigen::Ref<const Eigen::VectorXd>& from, Eigen::Ref<Eigen::VectorXd> x0) const {
  x0 = ocp_.initial_state();
  for (const FreeInitialComponent& f : free_initial_) x0[f.var] = std::clamp(from[f.var], f.lower, f.upper);
}

void AltroProblem::build_boxes() {
  auto add_bounds = [&](std::vector<BoxRow>& list, int var, int z, double lo, double hi,
                        const core::SoftPenalty* soft) {
    if (std::isfinite(lo)) list.push_back({var, z, lo, -1.0, false, soft});
    if (std::isfinite(hi)) list.push_back({var, z, hi, 1.0, false, soft});
  };
  for (int i = 0; i < nx_; ++i) {
    const int j = tangent_.tangent_index(i);
    if (j < 0) continue;
    // Soft bounds as the transcriptions have them (a goal component of x_N stays hard).
    add_bounds(boxes_mid_, i, j, ocp_.state_lower()[i], ocp_.state_upper()[i], n_ > 1 ? terms_.state_bound_soft(1, i) : nullptr);
    add_bounds(boxes_last_, i, j, ocp_.state_lower()[i], ocp_.state_upper()[i], terms_.state_bound_soft(n_, i));
  }
  for (int i = 0; i < nx_; ++i) {
    if (terms_.fixed_by_goal(i)) boxes_last_.push_back({i, tangent_.tangent_index(i), ocp_.goal()[i], 1.0, true, nullptr});
  }
  for (int i = 0; i < nu_; ++i) {
    add_bounds(boxes_first_, nx_ + i, ndx_ + i, ocp_.input_lower()[i], ocp_.input_upper()[i], nullptr);
    add_bounds(boxes_mid_, nx_ + i, ndx_ + i, ocp_.input_lower()[i], ocp_.input_upper()[i], nullptr);
  }
}

}  // namespace ocplab::backends::altro
