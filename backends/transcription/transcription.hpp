#pragma once
// A transcription turns a core::Ocp into a sparse core::Nlp and maps between NLP
// vectors and trajectories.
#include <memory>
#include <string>
#include <vector>

#include "core/nlp.hpp"
#include "core/ocp.hpp"

namespace ocplab::backends::transcription {

class StageTerms;

/// What hessian() returns.  exact: the Lagrangian Hessian (dynamics, costs and
/// constraints to second order).  gauss_newton: sigma times the costs'
/// Gauss-Newton matrix 2 J^T W J only -- positive semidefinite and cheap, without
/// the dynamics' curvature, which on long horizons is scaled by large cost-to-go
/// multipliers and makes the exact Hessian strongly indefinite.
enum class HessianMode { exact, gauss_newton };

/// One soft side of the NLP a transcription makes: the upper (g <= g_u, z <= z_u) or
/// lower side of constraint row `row` or of the bounds of variable `variable` (exactly
/// one of them >= 0), priced l1 v + l2/2 v^2 for its violation v (SoftTranscription).
struct SoftSide {
  int row = -1;
  int variable = -1;
  bool upper = true;
  core::SoftPenalty price{};
};

class Transcription : public core::Nlp {
 public:
  virtual void set_hessian_mode(HessianMode mode) { hessian_mode_ = mode; }
  [[nodiscard]] HessianMode hessian_mode() const { return hessian_mode_; }

  [[nodiscard]] virtual std::string name() const = 0;
  /// The initial point returned by initial_guess() (x: nx x (N+1), u: nu x N).
  virtual void set_guess(const core::Trajectory& guess) = 0;
  /// The trajectory encoded in z (t, x at every knot, u on every interval: the
  /// input held constant over the interval, or its mean for continuous inputs).
  [[nodiscard]] virtual core::Trajectory trajectory(std::span<const double> z) const = 0;
  /// The NLP vector of a trajectory (auxiliary variables, e.g. collocation
  /// midpoints, are filled consistently).
  [[nodiscard]] virtual std::vector<double> pack(const core::Trajectory& trajectory) const = 0;

  /// The sides of this NLP's rows and variable bounds that the OCP's soft
  /// constraints make soft (soft path rows; the state bounds where soft, variable
  /// bounds or rows as the transcription has them), for SoftTranscription.
  [[nodiscard]] virtual std::vector<SoftSide> soft_sides() const = 0;
  /// The slack variables of soft sides (SoftTranscription; 0 otherwise) and the largest
  /// of them in z: the soft constraints' accepted violation.
  [[nodiscard]] virtual int slack_count() const { return 0; }
  [[nodiscard]] virtual double max_slack(std::span<const double> /*z*/) const { return 0.0; }

 protected:
  HessianMode hessian_mode_ = HessianMode::exact;
};

/// True when every entry is finite (transcriptions refuse to evaluate otherwise).
bool all_finite(std::span<const double> v);
/// t_0 .. t_N of the OCP's grid (cumulative time steps).
std::vector<double> knot_times(const core::Ocp& ocp);
/// The initial state held at every knot with zero inputs (the default guess).
core::Trajectory hold_initial_state(const core::Ocp& ocp);

/// Appends the soft sides of stage k's path rows (SoftSide), which start at row `first`.
void add_soft_path_rows(const StageTerms& terms, int k, int first, std::vector<SoftSide>& sides);
/// Appends the soft sides of the finite bounds of state component i at stage k, held by
/// variable `variable` (or by row `row` when variable < 0).
void add_soft_state_bound(const StageTerms& terms, int k, int i, int variable, int row, std::vector<SoftSide>& sides);

/// Appends the lower triangle (row >= col) of a dense n x n block at (offset, offset).
void add_lower_triangle(core::SparsityPattern& pattern, int offset, int n);
/// Appends a dense rows x cols block at (row0, col0), row by row.
void add_dense_block(core::SparsityPattern& pattern, int row0, int col0, int rows, int cols);

/// The transcriptions by name or alias (core::transcription_table()): multiple_shooting,
/// collocation (Hermite-Simpson) and single_shooting (the condensed NLP over the
/// inputs); ValidationError("transcription", ...) otherwise.  An OCP with soft
/// constraints gets the transcription inside a SoftTranscription (slack variables).
std::unique_ptr<Transcription> make_transcription(const std::string& name, const core::Ocp& ocp);

}  // namespace ocplab::backends::transcription
