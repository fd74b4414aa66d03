#pragma once
// What ALTRO builds once from a core::Ocp and never changes: the dimensions, the
// tangent space of the state manifold, and the constraint rows of every stage.
//
// Constraints of stage k (c <= 0 for inequalities, c = 0 for equalities):
//   "box" rows on a single variable: input bounds (k < N), state bounds on
//   vector components (k >= 1), goal components of vector groups (k = N,
//   equalities);
//   "general" rows with dense Jacobians: path constraints (obstacles), then the
//   goal's quaternion rows Delta Theta(q_N, q_goal) = 0 (as the transcriptions).
// Soft state bounds and soft path constraints are such rows with a price
// (BoxRow::soft, general_soft()); AltroSolver prices them exactly.
// The slack rows s_k = 0 of the infeasible phase belong to the algorithm, not to
// the problem (AltroSolver).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "backends/transcription/stage_terms.hpp"
#include "core/manifold.hpp"
#include "core/ocp.hpp"

namespace ocplab::backends::altro {

/// A constraint row on one variable: c = sign (v - bound).
struct BoxRow {
  int var = 0;       // index into [x (nx); w (nw)]
  int z = 0;         // index into z = [dx (ndx); w (nw)]
  double bound = 0.0;
  double sign = 1.0;
  bool equality = false;
  const core::SoftPenalty* soft = nullptr;  // a soft state bound's price (nullptr: hard)
};

/// A free component of x_0 (core::Ocp::set_initial_state_free; a free-time problem's
/// duration T, core/time_scaling.hpp): a decision variable of the backward pass, kept
/// in [lower, upper] by its step.
struct FreeInitialComponent {
  int var = 0;  // index into x
  int z = 0;    // tangent index
  double lower = 0.0, upper = 0.0;
};

/// The violation of one row with value c: |c| for equalities, max(0, c) otherwise.
inline double violation(double c, bool equality) { return equality ? std::abs(c) : std::max(0.0, c); }

class AltroProblem {
 public:
  /// The OCP must outlive the problem.  Throws core::ValidationError ("altro") for an
  /// OCP that unsupported() rejects.
  explicit AltroProblem(const core::Ocp& ocp);

  /// Why ALTRO cannot solve this OCP ("" when it can).
  static std::string unsupported(const core::Ocp& ocp);

  [[nodiscard]] const core::Ocp& ocp() const { return ocp_; }
  [[nodiscard]] const core::TangentSpace& tangent() const { return tangent_; }
  /// The goal's quaternion rows, as the transcriptions have them.
  [[nodiscard]] const transcription::StageTerms& terms() const { return terms_; }
  [[nodiscard]] int horizon() const { return n_; }  // N
  [[nodiscard]] int nx() const { return nx_; }
  [[nodiscard]] int ndx() const { return ndx_; }
  [[nodiscard]] int nu() const { return nu_; }

  /// x_0's free components (empty for a fixed initial state).
  [[nodiscard]] const std::vector<FreeInitialComponent>& free_initial() const { return free_initial_; }
  /// The initial state of a trajectory whose first knot is `from`: the OCP's initial
  /// state, its free components taken from `from` clamped into their ranges.
  void initial_state(const Eigen::Ref<const Eigen::VectorXd>& from, Eigen::Ref<Eigen::VectorXd> x0) const;

  /// Stage k's box rows: input bounds at k = 0; state then input bounds at 0 < k < N;
  /// state bounds then goal components at k = N.
  [[nodiscard]] const std::vector<BoxRow>& boxes(int k) const {
    return k == 0 ? boxes_first_ : (k == n_ ? boxes_last_ : boxes_mid_);
  }
  [[nodiscard]] int general_rows(int k) const { return general_rows_[static_cast<std::size_t>(k)]; }
  [[nodiscard]] int max_general_rows() const { return max_general_rows_; }
  /// Whether general row `row` of stage k is an equality (the goal's quaternion rows).
  [[nodiscard]] bool general_equality(int k, int row) const {
    return k == n_ && row >= general_rows(k) - terms_.goal_rows();
  }
  /// The soft price of general row `row` of stage k (a soft path constraint), nullptr when hard.
  [[nodiscard]] const core::SoftPenalty* general_soft(int k, int row) const {
    return row < terms_.constraint_rows(k) ? terms_.row_soft(k, row) : nullptr;
  }

 private:
  void build_boxes();

  const core::Ocp& ocp_;
  core::TangentSpace tangent_;
  transcription::StageTerms terms_;
  int n_, nx_, ndx_, nu_;
  std::vector<FreeInitialComponent> free_initial_;
  std::vector<BoxRow> boxes_first_, boxes_mid_, boxes_last_;
  std::vector<int> general_rows_;
  int max_general_rows_ = 0;
};

}  // namespace ocplab::backends::altro
