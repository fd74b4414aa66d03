#pragma once
// Internal to backends/ipopt: the Ipopt::TNLP that forwards to a core::Nlp, and the Journal
// that captures Ipopt's messages.  Include only from backends/ipopt/*.cpp (it pulls in
// Ipopt's headers).
#include <IpJournalist.hpp>
#include <IpTNLP.hpp>
#include <chrono>
#include <cstdarg>
#include <functional>
#include <span>
#include <string>
#include <vector>

#include "backends/nlp_summary.hpp"
#include "core/nlp.hpp"
#include "core/status.hpp"

namespace ocplab::backends::detail {

using Clock = std::chrono::steady_clock;

/// The first failed evaluation of a solve (callbacks returning false, non-finite output or
/// throwing), plus how many failed in total.  Ipopt recovers from failures at trial points
/// by backtracking, so a fault matters only when the solve fails.
struct EvaluationFault {
  int count = 0;
  std::string callback;  // "objective", "gradient", "constraints", "jacobian", "hessian"
  std::string reason;    // "returned false", "returned nan at entry 3", "threw: ..."
  core::NanOrigin origin = core::NanOrigin::none;  // model (f, g) or derivative
  bool threw = false;
};

/// The problem data the adapter serves to Ipopt; spans refer to storage owned by the caller
/// that outlives the solve.  Sizes: z_* and start n, g_* m.
struct TnlpSetup {
  std::span<const double> z_l, z_u, g_l, g_u;
  std::span<const double> start;
  const NlpSolution* warm_multipliers = nullptr;  // nullptr or empty vectors = zeros
  bool exact_hessian = true;
  double wall_limit_s = 0.0;  // 0 = none; checked after every iteration
  Clock::time_point start_time;
  std::function<void(const IterationRecord&)> progress;  // called after every iteration (may be empty)
};

/// Forwards every Ipopt callback to the Nlp; never lets an exception escape; checks every
/// output for finiteness (a non-finite value is reported to Ipopt as a failed evaluation, so
/// Ipopt backtracks instead of factorizing NaN).
class NlpTnlp final : public Ipopt::TNLP {
 public:
  NlpTnlp(core::Nlp& nlp, const TnlpSetup& setup, std::vector<IterationRecord>& log);

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac_g,
                    Ipopt::Index& nnz_h_lag, IndexStyleEnum& index_style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
              Ipopt::Number& obj_value) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad_f) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* iRow, Ipopt::Index* jCol,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* iRow, Ipopt::Index* jCol, Ipopt::Number* values) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                             Ipopt::Number d_norm, Ipopt::Number regularization_size,
                             Ipopt::Number alpha_du, Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  /// True once finalize_solution ran; then the vectors below hold Ipopt's final point, with
  /// bound multipliers of absent bounds and fixed variables set to 0.
  [[nodiscard]] bool finalized() const { return finalized_; }
  [[nodiscard]] const NlpSolution& final_point() const { return final_; }
  [[nodiscard]] bool timed_out() const { return timed_out_; }
  /// The progress callback threw core::Interrupted (the solve was stopped).
  [[nodiscard]] bool interrupted() const { return interrupted_; }
  [[nodiscard]] const EvaluationFault& fault() const { return fault_; }
  [[nodiscard]] double function_time_s() const { return function_time_s_; }
  [[nodiscard]] double derivative_time_s() const { return derivative_time_s_; }
  [[nodiscard]] int function_evaluations() const { return function_evaluations_; }
  [[nodiscard]] int derivative_evaluations() const { return derivative_evaluations_; }

 private:
  // Runs body(reason) (true = evaluation succeeded; on false it may explain in reason), timing
  // it, catching every exception and recording the first fault.
  template <class Body>
  bool guarded(const char* callback, core::NanOrigin origin, bool derivative, Body&& body);
  void record_fault(const char* callback, core::NanOrigin origin, std::string reason, bool threw);

  core::Nlp& nlp_;
  TnlpSetup setup_;
  std::vector<IterationRecord>& log_;
  int n_;
  int m_;
  bool finalized_ = false;
  bool timed_out_ = false;
  bool interrupted_ = false;
  NlpSolution final_;
  EvaluationFault fault_;
  double function_time_s_ = 0.0;
  double derivative_time_s_ = 0.0;
  int function_evaluations_ = 0;
  int derivative_evaluations_ = 0;
};

/// A Journal that keeps the first max_chars characters of what it accepts and, independently
/// of that bound, the derivative checker's verdict ("No errors detected" / "detected N
/// error(s)").
class CaptureJournal final : public Ipopt::Journal {
 public:
  CaptureJournal(const std::string& name, std::size_t max_chars);

  [[nodiscard]] const std::string& text() const { return text_; }
  /// Sum of the error counts the derivative checker reported; -1 if it reported nothing.
  [[nodiscard]] int derivative_errors() const { return derivative_errors_; }

 protected:
  void PrintImpl(Ipopt::EJournalCategory category, Ipopt::EJournalLevel level,
                 const char* str) override;
  void PrintfImpl(Ipopt::EJournalCategory category, Ipopt::EJournalLevel level, const char* pformat,
                  va_list ap) override;
  void FlushBufferImpl() override {}

 private:
  void append(const char* str);

  std::size_t max_chars_;
  std::string text_;
  int derivative_errors_ = -1;
};

}  // namespace ocplab::backends::detail
