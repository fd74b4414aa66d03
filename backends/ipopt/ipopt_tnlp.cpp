#include "backends/ipopt/ipopt_tnlp.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <utility>

#include "core/interrupt.hpp"
#include "core/validation.hpp"

namespace ocplab::backends::detail {

namespace {

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// True when every value is finite; otherwise reason = "returned nan at entry 3".
bool all_finite(std::span<const double> values, std::string& reason) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      reason = "returned ";
      reason += core::format_number(values[i]);
      reason += " at entry ";
      reason += std::to_string(i);
      return false;
    }
  }
  return true;
}

}  // namespace

NlpTnlp::NlpTnlp(core::Nlp& nlp, const TnlpSetup& setup, std::vector<IterationRecord>& log)
    : nlp_(nlp), setup_(setup), log_(log), n_(nlp.num_variables()), m_(nlp.num_constraints()) {}

void NlpTnlp::record_fault(const char* callback, core::NanOrigin origin, std::string reason,
                           bool threw) {
  if (fault_.count++ > 0) return;
  fault_.callback = callback;
  fault_.reason = std::move(reason);
  fault_.origin = origin;
  fault_.threw = threw;
}

template <class Body>
bool NlpTnlp::guarded(const char* callback, core::NanOrigin origin, bool derivative, Body&& body) {
  const Clock::time_point t0 = Clock::now();
  bool ok = false;
  try {
    std::string reason;
    ok = body(reason);
    if (!ok)
      record_fault(callback, origin, reason.empty() ? "returned false" : std::move(reason), false);
  } catch (const std::exception& e) {
    std::string reason = "threw: ";
    reason += e.what();
    record_fault(callback, origin, std::move(reason), true);
    ok = false;
  } catch (...) {
    record_fault(callback, origin, "threw a non-standard exception", true);
    ok = false;
  }
  const double dt = seconds_since(t0);
  if (derivative) {
    derivative_time_s_ += dt;
    ++derivative_evaluations_;
  } else {
    function_time_s_ += dt;
    ++function_evaluations_;
  }
  return ok;
}

bool NlpTnlp::get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                           Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) {
  n = n_;
  m = m_;
  nnz_jac_g = nlp_.jacobian_structure().nnz();
  nnz_h_lag = setup_.exact_hessian ? nlp_.hessian_structure().nnz() : 0;
  index_style = C_STYLE;
  return true;
}

bool NlpTnlp::get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u,
                              Ipopt::Index m, Ipopt::Number* g_l, Ipopt::Number* g_u) {
  if (n != n_ || m != m_) return false;
  std::copy(setup_.z_l.begin(), setup_.z_l.end(), x_l);
  std::copy(setup_.z_u.begin(), setup_.z_u.end(), x_u);
  std::copy(setup_.g_l.begin(), setup_.g_l.end(), g_l);
  std::copy(setup_.g_u.begin(), setup_.g_u.end(), g_u);
  return true;
}

bool NlpTnlp::get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                                 Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m,
                                 bool init_lambda, Ipopt::Number* lambda) {
  if (n != n_ || m != m_) return false;
  if (init_x) std::copy(setup_.start.begin(), setup_.start.end(), x);
  const NlpSolution* warm = setup_.warm_multipliers;
  const auto fill = [](const std::vector<double>* from, Ipopt::Number* to, int size) {
    if (from != nullptr && static_cast<int>(from->size()) == size) {
      std::copy(from->begin(), from->end(), to);
    } else {
      std::fill(to, to + size, 0.0);
    }
  };
  if (init_z) {
    fill(warm != nullptr ? &warm->z_lower_multipliers : nullptr, z_L, n_);
    fill(warm != nullptr ? &warm->z_upper_multipliers : nullptr, z_U, n_);
  }
  if (init_lambda) fill(warm != nullptr ? &warm->lambda : nullptr, lambda, m_);
  return true;
}

bool NlpTnlp::eval_f(Ipopt::Index n, const Ipopt::Number* x, bool /*new_x*/,
                     Ipopt::Number& obj_value) {
  if (n != n_) return false;
  return guarded("objective", core::NanOrigin::model, false, [&](std::string& reason) {
    double f = 0.0;
    if (!nlp_.objective({x, static_cast<std::size_t>(n_)}, f)) return false;
    if (!all_finite({&f, 1}, reason)) return false;
    obj_value = f;
    return true;
  });
}

bool NlpTnlp::eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool /*new_x*/,
                          Ipopt::Number* grad_f) {
  if (n != n_) return false;
  return guarded("gradient", core::NanOrigin::derivative, true, [&](std::string& reason) {
    const std::span<double> out(grad_f, static_cast<std::size_t>(n_));
    if (!nlp_.gradient({x, static_cast<std::size_t>(n_)}, out)) return false;
    return all_finite(out, reason);
  });
}

bool NlpTnlp::eval_g(Ipopt::Index n, const Ipopt::Number* x, bool /*new_x*/, Ipopt::Index m,
                     Ipopt::Number* g) {
  if (n != n_ || m != m_) return false;
  if (m_ == 0) return true;
  return guarded("constraints", core::NanOrigin::model, false, [&](std::string& reason) {
    const std::span<double> out(g, static_cast<std::size_t>(m_));
    if (!nlp_.constraints({x, static_cast<std::size_t>(n_)}, out)) return false;
    return all_finite(out, reason);
  });
}

bool NlpTnlp::eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool /*new_x*/, Ipopt::Index m,
                         Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                         Ipopt::Number* values) {
  const core::SparsityPattern& pattern = nlp_.jacobian_structure();
  if (n != n_ || m != m_ || nele_jac != pattern.nnz()) return false;
  if (values == nullptr) {
    std::copy(pattern.rows.begin(), pattern.rows.end(), iRow);
    std::copy(pattern.cols.begin(), pattern.cols.end(), jCol);
    return true;
  }
  if (nele_jac == 0) return true;
  return guarded("jacobian", core::NanOrigin::derivative, true, [&](std::string& reason) {
    const std::span<double> out(values, static_cast<std::size_t>(nele_jac));
    if (!nlp_.jacobian({x, static_cast<std::size_t>(n_)}, out)) return false;
    return all_finite(out, reason);
  });
}

bool NlpTnlp::eval_h(Ipopt::Index n, const Ipopt::Number* x, bool /*new_x*/,
                     Ipopt::Number obj_factor, Ipopt::Index m, const Ipopt::Number* lambda,
                     bool /*new_lambda*/, Ipopt::Index nele_hess, Ipopt::Index* iRow,
                     Ipopt::Index* jCol, Ipopt::Number* values) {
  if (!setup_.exact_hessian) return false;
  const core::SparsityPattern& pattern = nlp_.hessian_structure();
  if (n != n_ || m != m_ || nele_hess != pattern.nnz()) return false;
  if (values == nullptr) {
    std::copy(pattern.rows.begin(), pattern.rows.end(), iRow);
    std::copy(pattern.cols.begin(), pattern.cols.end(), jCol);
    return true;
  }
  if (nele_hess == 0) return true;
  return guarded("hessian", core::NanOrigin::derivative, true, [&](std::string& reason) {
    const std::span<double> out(values, static_cast<std::size_t>(nele_hess));
    const std::span<const double> multipliers(lambda,
                                              lambda == nullptr ? 0 : static_cast<std::size_t>(m_));
    if (!nlp_.hessian({x, static_cast<std::size_t>(n_)}, obj_factor, multipliers, out))
      return false;
    return all_finite(out, reason);
  });
}

void NlpTnlp::finalize_solution(Ipopt::SolverReturn /*status*/, Ipopt::Index n,
                                const Ipopt::Number* x, const Ipopt::Number* z_L,
                                const Ipopt::Number* z_U, Ipopt::Index m,
                                const Ipopt::Number* /*g*/, const Ipopt::Number* lambda,
                                Ipopt::Number /*obj_value*/, const Ipopt::IpoptData* /*ip_data*/,
                                Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) {
  if (n != n_ || m != m_ || x == nullptr) return;
  try {
    final_.z.assign(x, x + n_);
    final_.lambda.assign(m_, 0.0);
    if (lambda != nullptr) final_.lambda.assign(lambda, lambda + m_);
    final_.z_lower_multipliers.assign(n_, 0.0);
    final_.z_upper_multipliers.assign(n_, 0.0);
    // Entries of absent bounds and of fixed variables carry no multiplier from Ipopt (fixed
    // variables are removed from its problem by fixed_variable_treatment = make_parameter):
    // they are 0 here; the caller recovers the fixed ones from stationarity.
    for (int i = 0; i < n_; ++i) {
      const bool fixed = setup_.z_l[i] == setup_.z_u[i];
      if (z_L != nullptr && std::isfinite(setup_.z_l[i]) && !fixed)
        final_.z_lower_multipliers[i] = z_L[i];
      if (z_U != nullptr && std::isfinite(setup_.z_u[i]) && !fixed)
        final_.z_upper_multipliers[i] = z_U[i];
    }
    finalized_ = true;
  } catch (...) {
    finalized_ = false;
  }
}

bool NlpTnlp::intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter,
                                    Ipopt::Number obj_value, Ipopt::Number inf_pr,
                                    Ipopt::Number inf_du, Ipopt::Number mu,
                                    Ipopt::Number /*d_norm*/, Ipopt::Number /*regularization_size*/,
                                    Ipopt::Number /*alpha_du*/, Ipopt::Number alpha_pr,
                                    Ipopt::Index ls_trials, const Ipopt::IpoptData* /*ip_data*/,
                                    Ipopt::IpoptCalculatedQuantities* /*ip_cq*/) {
  const double elapsed = seconds_since(setup_.start_time);
  try {
    IterationRecord r;
    r.iteration = iter;
    r.objective = obj_value;
    r.primal_infeasibility = inf_pr;
    r.dual_infeasibility = inf_du;
    r.mu = mu;
    r.line_search_trials = ls_trials;
    r.alpha_primal = alpha_pr;
    r.restoration = mode == Ipopt::RestorationPhaseMode;
    r.time_s = elapsed;
    log_.push_back(r);
    if (setup_.progress) setup_.progress(r);
    core::interruption_point();
  } catch (const core::Interrupted&) {
    interrupted_ = true;  // rethrown by IpoptSolver once Ipopt has returned
    return false;
  } catch (...) {
    // Losing a log record or a progress line must not stop the solve.
  }
  if (setup_.wall_limit_s > 0.0 && elapsed > setup_.wall_limit_s) {
    timed_out_ = true;
    return false;
  }
  return true;
}

CaptureJournal::CaptureJournal(const std::string& name, std::size_t max_chars)
    : Ipopt::Journal(name, Ipopt::J_NONE), max_chars_(max_chars) {}

void CaptureJournal::append(const char* str) {
  if (str == nullptr) return;
  // The checker prints each verdict in one call, so it is found whole in one chunk.
  int errors = 0;
  if (std::strstr(str, "No errors detected by derivative checker") != nullptr) {
    if (derivative_errors_ < 0) derivative_errors_ = 0;
  } else if (const char* hit = std::strstr(str, "Derivative checker detected");
             hit != nullptr && std::sscanf(hit, "Derivative checker detected %d", &errors) == 1) {
    derivative_errors_ = std::max(derivative_errors_, 0) + errors;
  }
  if (text_.size() < max_chars_)
    text_.append(str, std::min(std::strlen(str), max_chars_ - text_.size()));
}

void CaptureJournal::PrintImpl(Ipopt::EJournalCategory /*category*/, Ipopt::EJournalLevel /*level*/,
                               const char* str) {
  try {
    append(str);
  } catch (...) {
    // Capturing is best effort; Ipopt must not see an exception.
  }
}

void CaptureJournal::PrintfImpl(Ipopt::EJournalCategory /*category*/,
                                Ipopt::EJournalLevel /*level*/, const char* pformat, va_list ap) {
  try {
    va_list copy;
    va_copy(copy, ap);
    const int length = std::vsnprintf(nullptr, 0, pformat, copy);
    va_end(copy);
    if (length < 0) return;
    std::string buffer(static_cast<std::size_t>(length) + 1, '\0');
    std::vsnprintf(buffer.data(), buffer.size(), pformat, ap);
    append(buffer.c_str());
  } catch (...) {
    // Capturing is best effort; Ipopt must not see an exception.
  }
}

}  // namespace ocplab::backends::detail
