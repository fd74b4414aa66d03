#include "backends/transcription/transcription.hpp"

#include <cmath>

#include "backends/transcription/collocation.hpp"
#include "backends/transcription/multiple_shooting.hpp"
#include "backends/transcription/single_shooting.hpp"
#include "backends/transcription/soft_transcription.hpp"
#include "backends/transcription/stage_terms.hpp"
#include "core/transcription_kind.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::transcription {

bool all_finite(std::span<const double> v) {
  for (double d : v) {
    if (!std::isfinite(d)) return false;
  }
  return true;
}

std::vector<double> knot_times(const core::Ocp& ocp) {
  std::vector<double> t(static_cast<std::size_t>(ocp.horizon() + 1), 0.0);
  for (int k = 0; k < ocp.horizon(); ++k) {
    t[static_cast<std::size_t>(k + 1)] = t[static_cast<std::size_t>(k)] + ocp.time_steps()[static_cast<std::size_t>(k)];
  }
  return t;
}

core::Trajectory hold_initial_state(const core::Ocp& ocp) {
  core::Trajectory hold;
  hold.x = ocp.initial_state().replicate(1, ocp.horizon() + 1);
  hold.u = Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon());
  return hold;
}

void add_lower_triangle(core::SparsityPattern& pattern, int offset, int n) {
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c <= r; ++c) pattern.add(offset + r, offset + c);
  }
}

void add_dense_block(core::SparsityPattern& pattern, int row0, int col0, int rows, int cols) {
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) pattern.add(row0 + r, col0 + c);
  }
}

void add_soft_path_rows(const StageTerms& terms, int k, int first, std::vector<SoftSide>& sides) {
  for (int i = 0; i < terms.constraint_rows(k); ++i) {
    if (const core::SoftPenalty* p = terms.row_soft(k, i)) sides.push_back({first + i, -1, true, *p});
  }
}

void add_soft_state_bound(const StageTerms& terms, int k, int i, int variable, int row, std::vector<SoftSide>& sides) {
  const core::SoftPenalty* p = terms.state_bound_soft(k, i);
  if (p == nullptr) return;
  const core::Ocp& ocp = terms.ocp();
  const int r = variable >= 0 ? -1 : row;
  if (std::isfinite(ocp.state_lower()[i])) sides.push_back({r, variable, false, *p});
  if (std::isfinite(ocp.state_upper()[i])) sides.push_back({r, variable, true, *p});
}

namespace {
std::unique_ptr<Transcription> make_plain(const std::string& name, const core::Ocp& ocp) {
  switch (core::transcription_table().parse("transcription", name)) {
    case core::TranscriptionKind::multiple_shooting: return std::make_unique<MultipleShootingNlp>(ocp);
    case core::TranscriptionKind::collocation: return std::make_unique<HermiteSimpsonNlp>(ocp);
    case core::TranscriptionKind::single_shooting: return std::make_unique<SingleShootingNlp>(ocp);
  }
  throw core::ValidationError("transcription", "unknown transcription '" + name + "'");
}
}  // namespace

std::unique_ptr<Transcription> make_transcription(const std::string& name, const core::Ocp& ocp) {
  std::unique_ptr<Transcription> plain = make_plain(name, ocp);
  if (!ocp.has_soft_constraints()) return plain;
  return std::make_unique<SoftTranscription>(std::move(plain));
}

}  // namespace ocplab::backends::transcription
