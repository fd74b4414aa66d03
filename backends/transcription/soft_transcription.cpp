#include "backends/transcription/soft_transcription.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/validation.hpp"

namespace ocplab::backends::transcription {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
std::size_t idx(int i) { return static_cast<std::size_t>(i); }
}  // namespace

SoftTranscription::SoftTranscription(std::unique_ptr<Transcription> inner)
    : inner_(std::move(inner)),
      sides_(inner_->soft_sides()),
      n_(inner_->num_variables()),
      m_(inner_->num_constraints()),
      ns_(static_cast<int>(sides_.size())) {
  hessian_mode_ = inner_->hessian_mode();
  std::vector<double> zl(idx(n_)), zu(idx(n_)), gl(idx(m_)), gu(idx(m_));
  inner_->bounds(zl, zu, gl, gu);
  // Which soft sides each row has.
  std::vector<char> soft_upper(idx(m_), 0), soft_lower(idx(m_), 0);
  for (const SoftSide& s : sides_) {
    if ((s.row >= 0) == (s.variable >= 0) || s.row >= m_ || s.variable >= n_) {
      throw core::ValidationError("soft constraints", "a soft side names neither or both of a row and a variable");
    }
    if (s.row >= 0) (s.upper ? soft_upper : soft_lower)[idx(s.row)] = 1;
  }
  // In place: a row's upper side when its lower side is infinite or soft too, its lower
  // side when its upper side is infinite.  Every other soft side is an appended row.
  slacks_.resize(idx(ns_));
  int next_row = m_;
  for (int s = 0; s < ns_; ++s) {
    const SoftSide& side = sides_[idx(s)];
    Slack& slack = slacks_[idx(s)];
    slack.sign = side.upper ? -1.0 : 1.0;
    if (side.variable >= 0) {
      slack.row = next_row++;
      slack.variable = side.variable;
      continue;
    }
    const auto r = idx(side.row);
    const bool in_place = side.upper ? (!std::isfinite(gl[r]) || soft_lower[r]) : !std::isfinite(gu[r]);
    if (in_place) {
      slack.row = side.row;
    } else {
      slack.row = next_row++;
      slack.copy_of = side.row;
    }
  }
  extra_ = next_row - m_;
  // Jacobian: the inner entries, then per slack its copied row's entries and its own.
  const core::SparsityPattern& inner_jac = inner_->jacobian_structure();
  inner_jac_nnz_ = inner_jac.nnz();
  row_entries_.resize(idx(m_));
  for (int e = 0; e < inner_jac_nnz_; ++e) row_entries_[idx(inner_jac.rows[idx(e)])].push_back(e);
  jac_ = inner_jac;
  for (int s = 0; s < ns_; ++s) {
    const Slack& slack = slacks_[idx(s)];
    if (slack.copy_of >= 0) {
      for (const int e : row_entries_[idx(slack.copy_of)]) jac_.add(slack.row, inner_jac.cols[idx(e)]);
    } else if (slack.variable >= 0) {
      jac_.add(slack.row, slack.variable);
    }
    jac_.add(slack.row, n_ + s);
  }
  hess_ = inner_->hessian_structure();
  inner_hess_nnz_ = hess_.nnz();
  for (int s = 0; s < ns_; ++s) hess_.add(n_ + s, n_ + s);
  lambda_inner_.resize(idx(m_));
  g_scratch_.resize(idx(m_));
  xi_guess_.assign(idx(ns_), 0.0);
  std::vector<double> z0(idx(n_));
  inner_->initial_guess(z0);
  violations(z0, xi_guess_);
}

void SoftTranscription::set_hessian_mode(HessianMode mode) {
  hessian_mode_ = mode;
  inner_->set_hessian_mode(mode);
}

void SoftTranscription::bounds(std::span<double> z_l, std::span<double> z_u, std::span<double> g_l,
                               std::span<double> g_u) const {
  inner_->bounds(z_l.first(idx(n_)), z_u.first(idx(n_)), g_l.first(idx(m_)), g_u.first(idx(m_)));
  for (std::size_t r = idx(m_); r < g_l.size(); ++r) {
    g_l[r] = -kInf;
    g_u[r] = kInf;
  }
  for (int s = 0; s < ns_; ++s) {
    const SoftSide& side = sides_[idx(s)];
    const Slack& slack = slacks_[idx(s)];
    z_l[idx(n_ + s)] = 0.0;
    z_u[idx(n_ + s)] = kInf;
    const auto row = idx(slack.row);
    if (slack.variable >= 0) {
      // The variable's soft side moves to its row.
      const auto v = idx(slack.variable);
      if (side.upper) {
        g_u[row] = z_u[v];
        z_u[v] = kInf;
      } else {
        g_l[row] = z_l[v];
        z_l[v] = -kInf;
      }
    } else if (slack.copy_of >= 0) {
      // The inner row's soft side moves to the copy.
      const auto r = idx(slack.copy_of);
      if (side.upper) {
        g_u[row] = g_u[r];
        g_u[r] = kInf;
      } else {
        g_l[row] = g_l[r];
        g_l[r] = -kInf;
      }
    }
  }
}

void SoftTranscription::violations(std::span<const double> z, std::span<double> xi) const {
  std::vector<double> zl(idx(n_)), zu(idx(n_)), gl(idx(m_)), gu(idx(m_));
  inner_->bounds(zl, zu, gl, gu);
  const bool rows_ok = inner_->constraints(z, g_scratch_);
  for (int s = 0; s < ns_; ++s) {
    const SoftSide& side = sides_[idx(s)];
    double v = 0.0;
    if (side.variable >= 0) {
      const auto i = idx(side.variable);
      v = side.upper ? z[i] - zu[i] : zl[i] - z[i];
    } else if (rows_ok) {
      const auto r = idx(side.row);
      v = side.upper ? g_scratch_[r] - gu[r] : gl[r] - g_scratch_[r];
    }
    xi[idx(s)] = std::isfinite(v) ? std::max(0.0, v) : 0.0;
  }
}

void SoftTranscription::initial_guess(std::span<double> z) const {
  inner_->initial_guess(z.first(idx(n_)));
  std::copy(xi_guess_.begin(), xi_guess_.end(), z.begin() + n_);
}

void SoftTranscription::set_guess(const core::Trajectory& guess) {
  inner_->set_guess(guess);
  std::vector<double> z0(idx(n_));
  inner_->initial_guess(z0);
  violations(z0, xi_guess_);
}

core::Trajectory SoftTranscription::trajectory(std::span<const double> z) const {
  return inner_->trajectory(z.first(idx(n_)));
}

std::vector<double> SoftTranscription::pack(const core::Trajectory& trajectory) const {
  std::vector<double> z = inner_->pack(trajectory);
  z.resize(idx(n_ + ns_), 0.0);
  violations(std::span<const double>(z).first(idx(n_)), std::span<double>(z).subspan(idx(n_)));
  return z;
}

double SoftTranscription::penalty(std::span<const double> z) const {
  double p = 0.0;
  for (int s = 0; s < ns_; ++s) {
    const double xi = z[idx(n_ + s)];
    const core::SoftPenalty& price = sides_[idx(s)].price;
    p += price.l1 * xi + 0.5 * price.l2 * xi * xi;
  }
  return p;
}

double SoftTranscription::max_slack(std::span<const double> z) const {
  double m = 0.0;
  for (int s = 0; s < ns_; ++s) m = std::max(m, z[idx(n_ + s)]);
  return m;
}

bool SoftTranscription::objective(std::span<const double> z, double& f) {
  if (!inner_->objective(z.first(idx(n_)), f)) return false;
  f += penalty(z);
  return std::isfinite(f);
}

bool SoftTranscription::gradient(std::span<const double> z, std::span<double> grad) {
  if (!inner_->gradient(z.first(idx(n_)), grad.first(idx(n_)))) return false;
  for (int s = 0; s < ns_; ++s) {
    const core::SoftPenalty& price = sides_[idx(s)].price;
    grad[idx(n_ + s)] = price.l1 + price.l2 * z[idx(n_ + s)];
  }
  return all_finite(grad);
}

bool SoftTranscription::constraints(std::span<const double> z, std::span<double> g) {
  if (!inner_->constraints(z.first(idx(n_)), g.first(idx(m_)))) return false;
  for (int s = 0; s < ns_; ++s) {
    const Slack& slack = slacks_[idx(s)];
    const double base = slack.variable >= 0 ? z[idx(slack.variable)]
                        : slack.copy_of >= 0 ? g[idx(slack.copy_of)]
                                             : 0.0;
    const auto row = idx(slack.row);
    if (slack.row >= m_) g[row] = base;
    g[row] += slack.sign * z[idx(n_ + s)];
  }
  return all_finite(g);
}

bool SoftTranscription::jacobian(std::span<const double> z, std::span<double> values) {
  if (!inner_->jacobian(z.first(idx(n_)), values.first(idx(inner_jac_nnz_)))) return false;
  auto v = idx(inner_jac_nnz_);
  for (int s = 0; s < ns_; ++s) {
    const Slack& slack = slacks_[idx(s)];
    if (slack.copy_of >= 0) {
      for (const int e : row_entries_[idx(slack.copy_of)]) values[v++] = values[idx(e)];
    } else if (slack.variable >= 0) {
      values[v++] = 1.0;
    }
    values[v++] = slack.sign;
  }
  return all_finite(values);
}

bool SoftTranscription::hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
                                std::span<double> values) {
  std::copy(lambda.begin(), lambda.begin() + m_, lambda_inner_.begin());
  for (const Slack& slack : slacks_) {
    if (slack.copy_of >= 0) lambda_inner_[idx(slack.copy_of)] += lambda[idx(slack.row)];
  }
  if (!inner_->hessian(z.first(idx(n_)), sigma, lambda_inner_, values.first(idx(inner_hess_nnz_)))) return false;
  for (int s = 0; s < ns_; ++s) values[idx(inner_hess_nnz_ + s)] = sigma * sides_[idx(s)].price.l2;
  return true;
}

}  // namespace ocplab::backends::transcription
