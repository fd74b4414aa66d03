#pragma once
// A transcription turns a core::Ocp into a sparse core::Nlp and maps between NLP
// vectors and trajectories.
#include <memory>
#include <string>
#include <vector>

#include "core/nlp.hpp"
#include "core/ocp.hpp"

namespace ocplab::backends::transcription {

class Transcription : public core::Nlp {
 public:
  [[nodiscard]] virtual std::string name() const = 0;
  /// The initial point returned by initial_guess() (x: nx x (N+1), u: nu x N).
  virtual void set_guess(const core::Trajectory& guess) = 0;
  /// The trajectory encoded in z (t, x at every knot, u on every interval: the
  /// input held constant over the interval, or its mean for continuous inputs).
  [[nodiscard]] virtual core::Trajectory trajectory(std::span<const double> z) const = 0;
  /// The NLP vector of a trajectory (auxiliary variables, e.g. collocation
  /// midpoints, are filled consistently).
  [[nodiscard]] virtual std::vector<double> pack(const core::Trajectory& trajectory) const = 0;
};

/// Appends the lower triangle (row >= col) of a dense n x n block at (offset, offset).
void add_lower_triangle(core::SparsityPattern& pattern, int offset, int n);
/// Appends a dense rows x cols block at (row0, col0), row by row.
void add_dense_block(core::SparsityPattern& pattern, int row0, int col0, int rows, int cols);

/// The transcriptions by name: "multiple_shooting" (alias "ms") and
/// "collocation" (Hermite-Simpson); ValidationError("transcription", ...) otherwise.
std::unique_ptr<Transcription> make_transcription(const std::string& name, const core::Ocp& ocp);
std::vector<std::string> transcription_names();

}  // namespace ocplab::backends::transcription
