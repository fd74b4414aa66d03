#pragma once
// Soft constraints in an NLP transcription: explicit slack variables.
//
// A transcription of an OCP with soft constraints lists its soft sides
// (Transcription::soft_sides(): soft path rows g <= 0, and the state bounds where
// soft, as variable bounds z_l <= z <= z_u or as rows).  SoftTranscription wraps it
// and gives every soft side a slack xi >= 0 with the exact-penalty price
//
//   minimize f(z) + sum_s l1_s xi_s + l2_s / 2 xi_s^2
//   subject to the inner NLP's rows and bounds, with each soft side relaxed:
//     an upper side of a row    g_r(z) - xi <= g_u     (lower: g_r(z) + xi >= g_l)
//     an upper variable bound   z_v - xi <= z_u        (lower: z_v + xi >= z_l),
//   xi >= 0.
//
// Variables z' = [z (inner); xi (one per soft side, in soft_sides() order)].  Rows
// g' = [the inner rows, a soft side with the row's other side infinite relaxed in
// place; then one appended row per other soft side: a copy of the inner row (the
// other side of that row finite) or the variable's bound row].  Derivatives are
// exact: the gradient gains l1 + l2 xi, the Jacobian -1 / +1 per slack (and the
// copied rows' entries), the Lagrangian Hessian sigma l2 on each slack's diagonal
// (a copied row's multiplier is added to its inner row's for the inner Hessian).
//
// At a solution xi_s = max(0, violation of the side) up to the solver's tolerance:
// the relaxed rows hold, so the NLP's constraint violation (c_max) measures the
// hard constraints only, and max_slack() is the soft sides' accepted violation.
// With l1 above a side's optimal multiplier the solution is the hard problem's
// whenever that is feasible (the penalty is exact).
#include <memory>
#include <vector>

#include "backends/transcription/transcription.hpp"

namespace ocplab::backends::transcription {

class SoftTranscription : public Transcription {
 public:
  explicit SoftTranscription(std::unique_ptr<Transcription> inner);

  [[nodiscard]] const Transcription& inner() const { return *inner_; }
  [[nodiscard]] std::string name() const override { return inner_->name(); }
  void set_hessian_mode(HessianMode mode) override;

  [[nodiscard]] int num_variables() const override { return n_ + ns_; }
  [[nodiscard]] int num_constraints() const override { return m_ + extra_; }
  void bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
              std::span<double> g_u) const override;
  void initial_guess(std::span<double> z) const override;
  bool objective(std::span<const double> z, double& f) override;
  bool gradient(std::span<const double> z, std::span<double> grad) override;
  bool constraints(std::span<const double> z, std::span<double> g) override;
  [[nodiscard]] const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> z, std::span<double> values) override;
  [[nodiscard]] bool has_hessian() const override { return inner_->has_hessian(); }
  [[nodiscard]] const core::SparsityPattern& hessian_structure() const override { return hess_; }
  bool hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
               std::span<double> values) override;

  /// The inner guess; each slack the violation of its side there (so that the
  /// start satisfies the relaxed rows).
  void set_guess(const core::Trajectory& guess) override;
  [[nodiscard]] core::Trajectory trajectory(std::span<const double> z) const override;
  /// The inner vector and, for the slacks, the sides' violations at that point.
  [[nodiscard]] std::vector<double> pack(const core::Trajectory& trajectory) const override;
  [[nodiscard]] std::vector<SoftSide> soft_sides() const override { return sides_; }
  [[nodiscard]] int slack_count() const override { return ns_; }
  [[nodiscard]] double max_slack(std::span<const double> z) const override;
  /// The penalty sum l1 xi + l2/2 xi^2 at z.
  [[nodiscard]] double penalty(std::span<const double> z) const;

 private:
  /// How slack s enters the rows.
  struct Slack {
    int row = 0;         // the row of g' it relaxes (inner row, or an appended one)
    double sign = -1.0;  // its coefficient in that row: -1 upper side, +1 lower side
    int copy_of = -1;    // an appended copy of this inner row (-1: in place, or a variable's row)
    int variable = -1;   // an appended bound row on this inner variable
  };
  /// The slacks' violations at the inner point z (into xi).
  void violations(std::span<const double> z, std::span<double> xi) const;

  std::unique_ptr<Transcription> inner_;
  std::vector<SoftSide> sides_;
  std::vector<Slack> slacks_;
  int n_ = 0, m_ = 0, ns_ = 0, extra_ = 0, inner_jac_nnz_ = 0, inner_hess_nnz_ = 0;
  core::SparsityPattern jac_, hess_;
  /// Per inner row, the indices of its entries in the inner Jacobian's values.
  std::vector<std::vector<int>> row_entries_;
  std::vector<double> xi_guess_;
  // Scratch.
  std::vector<double> lambda_inner_;
  mutable std::vector<double> g_scratch_;
};

}  // namespace ocplab::backends::transcription
