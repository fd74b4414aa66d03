#include "backends/ipopt/ipopt_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <exception>
#include <mutex>
#include <string_view>
#include <tuple>

#include "backends/ipopt/ipopt_options.hpp"
#include "backends/ipopt/ipopt_tnlp.hpp"
#include "core/interrupt.hpp"
#include "core/validation.hpp"

namespace ocplab::backends {

namespace {

using core::NanOrigin;
using core::Status;
using core::StatusCode;
using detail::Clock;

struct ReturnInfo {
  Ipopt::ApplicationReturnStatus native;
  std::string_view name;
  StatusCode code;
  std::string_view meaning;
};

// Every ApplicationReturnStatus of Ipopt 3.11 (IpReturnCodes_inc.h), in header order.
constexpr std::array kReturnTable{
    ReturnInfo{Ipopt::Solve_Succeeded, "Solve_Succeeded", StatusCode::success,
               "optimal solution found to tol and constr_viol_tol"},
    ReturnInfo{Ipopt::Solved_To_Acceptable_Level, "Solved_To_Acceptable_Level",
               StatusCode::acceptable, "solved to the acceptable tolerances only"},
    ReturnInfo{Ipopt::Infeasible_Problem_Detected, "Infeasible_Problem_Detected",
               StatusCode::locally_infeasible,
               "converged to a stationary point of the constraint violation"},
    ReturnInfo{Ipopt::Search_Direction_Becomes_Too_Small, "Search_Direction_Becomes_Too_Small",
               StatusCode::no_progress, "search direction became too small to make progress"},
    ReturnInfo{Ipopt::Diverging_Iterates, "Diverging_Iterates", StatusCode::diverged,
               "iterates diverged (|z| exceeded diverging_iterates_tol)"},
    ReturnInfo{Ipopt::User_Requested_Stop, "User_Requested_Stop", StatusCode::timeout,
               "stopped by the adapter's wall-clock limit (its only reason to stop Ipopt)"},
    ReturnInfo{Ipopt::Feasible_Point_Found, "Feasible_Point_Found", StatusCode::acceptable,
               "feasible point found for a square problem; optimality not verified"},
    ReturnInfo{Ipopt::Maximum_Iterations_Exceeded, "Maximum_Iterations_Exceeded",
               StatusCode::max_iterations, "max_iter reached"},
    ReturnInfo{Ipopt::Restoration_Failed, "Restoration_Failed", StatusCode::no_progress,
               "feasibility restoration failed"},
    ReturnInfo{Ipopt::Error_In_Step_Computation, "Error_In_Step_Computation",
               StatusCode::no_progress,
               "could not compute a step (KKT system singular even after regularization)"},
    ReturnInfo{Ipopt::Maximum_CpuTime_Exceeded, "Maximum_CpuTime_Exceeded", StatusCode::timeout,
               "max_cpu_time reached"},
    ReturnInfo{Ipopt::Not_Enough_Degrees_Of_Freedom, "Not_Enough_Degrees_Of_Freedom",
               StatusCode::invalid_input, "more equality constraints than free variables"},
    ReturnInfo{Ipopt::Invalid_Problem_Definition, "Invalid_Problem_Definition",
               StatusCode::invalid_input, "problem definition rejected"},
    ReturnInfo{Ipopt::Invalid_Option, "Invalid_Option", StatusCode::invalid_input,
               "an option was rejected"},
    ReturnInfo{Ipopt::Invalid_Number_Detected, "Invalid_Number_Detected", StatusCode::nan_detected,
               "an evaluation failed or returned a non-finite value where Ipopt cannot recover"},
    ReturnInfo{Ipopt::Unrecoverable_Exception, "Unrecoverable_Exception",
               StatusCode::internal_error, "Ipopt raised an unrecoverable exception"},
    ReturnInfo{Ipopt::NonIpopt_Exception_Thrown, "NonIpopt_Exception_Thrown",
               StatusCode::internal_error, "a non-Ipopt exception reached Ipopt"},
    ReturnInfo{Ipopt::Insufficient_Memory, "Insufficient_Memory", StatusCode::internal_error,
               "out of memory"},
    ReturnInfo{Ipopt::Internal_Error, "Internal_Error", StatusCode::internal_error,
               "Ipopt internal error"},
};

// Ipopt 3.11 with sequential MUMPS keeps process-global state (MUMPS instance counting,
// its dummy MPI); solves are therefore serialized.
std::mutex& ipopt_mutex() {
  static std::mutex mutex;
  return mutex;
}

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The problem read once from the Nlp and checked before Ipopt sees it.
struct ProblemData {
  int n = 0;
  int m = 0;
  std::vector<double> z_l, z_u, g_l, g_u, start;
  bool any_fixed = false;
};

// Appends "; <text>" (or sets it when message is empty).
void append_note(std::string& message, std::string_view text) {
  if (!message.empty()) message += "; ";
  message += text;
}

std::string index_field(std::string_view name, std::size_t i) {
  std::string s(name);
  s += "[";
  s += std::to_string(i);
  s += "]";
  return s;
}

// Checks bounds for NaN and lo > hi; returns "" or "field: reason".
std::string check_bounds(std::string_view lo_name, std::string_view hi_name,
                         const std::vector<double>& lo, const std::vector<double>& hi) {
  for (std::size_t i = 0; i < lo.size(); ++i) {
    if (std::isnan(lo[i])) return index_field(lo_name, i) + ": is nan";
    if (std::isnan(hi[i])) return index_field(hi_name, i) + ": is nan";
    if (lo[i] > hi[i]) {
      return index_field(lo_name, i) + ": exceeds " + index_field(hi_name, i) + " (" +
             core::format_number(lo[i]) + " > " + core::format_number(hi[i]) + ")";
    }
    if (lo[i] == hi[i] && !std::isfinite(lo[i])) {
      return index_field(lo_name, i) + ": equal infinite bounds (" + core::format_number(lo[i]) +
             ")";
    }
  }
  return {};
}

// Checks a triplet pattern: indices inside rows x cols, and row >= col when lower_only.
std::string check_pattern(std::string_view name, const core::SparsityPattern& p, int rows, int cols,
                          bool lower_only) {
  if (p.rows.size() != p.cols.size()) return std::string(name) + ": rows and cols differ in size";
  for (std::size_t k = 0; k < p.rows.size(); ++k) {
    const int r = p.rows[k];
    const int c = p.cols[k];
    if (r < 0 || r >= rows || c < 0 || c >= cols) {
      return index_field(name, k) + ": entry (" + std::to_string(r) + ", " + std::to_string(c) +
             ") outside " + std::to_string(rows) + " x " + std::to_string(cols);
    }
    if (lower_only && r < c) {
      return index_field(name, k) + ": entry (" + std::to_string(r) + ", " + std::to_string(c) +
             ") above the diagonal (the Hessian lists the lower triangle)";
    }
  }
  return {};
}

// Reads and validates sizes, bounds, patterns and the start.  Returns a failure status, or
// success with `data` filled.
Status read_problem(core::Nlp& nlp, bool exact_hessian, const NlpSolution* warm,
                    bool use_warm_multipliers, ProblemData& data) {
  const auto invalid = [](std::string message) {
    return Status{StatusCode::invalid_input, NanOrigin::none, 0, std::move(message)};
  };
  data.n = nlp.num_variables();
  data.m = nlp.num_constraints();
  if (data.n <= 0)
    return invalid("nlp.num_variables: must be positive (got " + std::to_string(data.n) + ")");
  if (data.m < 0)
    return invalid("nlp.num_constraints: must be >= 0 (got " + std::to_string(data.m) + ")");
  const auto n = static_cast<std::size_t>(data.n);
  const auto m = static_cast<std::size_t>(data.m);
  data.z_l.assign(n, 0.0);
  data.z_u.assign(n, 0.0);
  data.g_l.assign(m, 0.0);
  data.g_u.assign(m, 0.0);
  nlp.bounds(data.z_l, data.z_u, data.g_l, data.g_u);
  if (std::string e = check_bounds("z_l", "z_u", data.z_l, data.z_u); !e.empty())
    return invalid("nlp." + e);
  if (std::string e = check_bounds("g_l", "g_u", data.g_l, data.g_u); !e.empty())
    return invalid("nlp." + e);
  for (std::size_t i = 0; i < n; ++i) data.any_fixed = data.any_fixed || data.z_l[i] == data.z_u[i];
  if (std::string e =
          check_pattern("jacobian_structure", nlp.jacobian_structure(), data.m, data.n, false);
      !e.empty()) {
    return invalid("nlp." + e);
  }
  if (exact_hessian) {
    if (std::string e =
            check_pattern("hessian_structure", nlp.hessian_structure(), data.n, data.n, true);
        !e.empty()) {
      return invalid("nlp." + e);
    }
  }
  std::string_view start_name = "nlp.initial_guess";
  if (warm != nullptr && !warm->z.empty()) {
    if (warm->z.size() != n) {
      return invalid("warm.z: size " + std::to_string(warm->z.size()) + " != num_variables " +
                     std::to_string(n));
    }
    data.start = warm->z;
    start_name = "warm.z";
  } else {
    data.start.assign(n, 0.0);
    nlp.initial_guess(data.start);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(data.start[i])) {
      return Status{StatusCode::nan_detected, NanOrigin::input, 0,
                    index_field(start_name, i) + ": " + core::format_number(data.start[i])};
    }
  }
  if (warm != nullptr && use_warm_multipliers) {
    const auto check = [&](std::string_view field, const std::vector<double>& v,
                           std::size_t size) -> std::string {
      if (!v.empty() && v.size() != size) {
        return std::string(field) + ": size " + std::to_string(v.size()) +
               " != " + std::to_string(size);
      }
      for (std::size_t i = 0; i < v.size(); ++i) {
        if (!std::isfinite(v[i])) return index_field(field, i) + ": " + core::format_number(v[i]);
      }
      return {};
    };
    for (const auto& [field, v, size] :
         {std::tuple{"warm.lambda", &warm->lambda, m},
          std::tuple{"warm.z_lower_multipliers", &warm->z_lower_multipliers, n},
          std::tuple{"warm.z_upper_multipliers", &warm->z_upper_multipliers, n}}) {
      if (std::string e = check(field, *v, size); !e.empty()) return invalid(e);
    }
  }
  return Status::Success();
}

// Bound multipliers of fixed variables from stationarity: z_L - z_U = grad f + J^T lambda.
bool recover_fixed_multipliers(core::Nlp& nlp, const ProblemData& data, NlpSolution& s) {
  std::vector<double> r(static_cast<std::size_t>(data.n));
  const core::SparsityPattern& pattern = nlp.jacobian_structure();
  std::vector<double> jac(static_cast<std::size_t>(pattern.nnz()));
  try {
    if (!nlp.gradient(s.z, r)) return false;
    if (pattern.nnz() > 0 && !nlp.jacobian(s.z, jac)) return false;
  } catch (...) {
    return false;
  }
  for (std::size_t k = 0; k < jac.size(); ++k) {
    r[static_cast<std::size_t>(pattern.cols[k])] +=
        jac[k] * s.lambda[static_cast<std::size_t>(pattern.rows[k])];
  }
  for (std::size_t i = 0; i < r.size(); ++i) {
    if (data.z_l[i] != data.z_u[i]) continue;
    if (!std::isfinite(r[i])) return false;
    s.z_lower_multipliers[i] = std::max(r[i], 0.0);
    s.z_upper_multipliers[i] = std::max(-r[i], 0.0);
  }
  return true;
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// Ipopt's captured error output on one line (whitespace runs collapsed), at most 300 chars.
std::string condensed(const std::string& text) {
  std::string out;
  for (const char c : text) {
    const bool space = c == ' ' || c == '\n' || c == '\t' || c == '\r';
    if (space) {
      if (!out.empty() && out.back() != ' ') out += ' ';
    } else {
      out += c;
    }
    if (out.size() >= 300) break;
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

}  // namespace

std::vector<int> ipopt_return_codes() {
  std::vector<int> codes;
  for (const ReturnInfo& info : kReturnTable) codes.push_back(static_cast<int>(info.native));
  return codes;
}

Status map_ipopt_status(int native_code) {
  for (const ReturnInfo& info : kReturnTable) {
    if (static_cast<int>(info.native) == native_code) {
      std::string message(info.name);
      message += ": ";
      message += info.meaning;
      return Status{info.code, NanOrigin::none, native_code, std::move(message)};
    }
  }
  return Status{StatusCode::internal_error, NanOrigin::none, native_code,
                "unknown Ipopt return status " + std::to_string(native_code)};
}

NlpSummary solve_with_ipopt(core::Nlp& nlp, const IpoptOptions& options, NlpSolution& solution,
                            const NlpSolution* warm) {
  const Clock::time_point t0 = Clock::now();
  NlpSummary summary;
  summary.backend = "ipopt";
  solution = NlpSolution{};
  const auto finish = [&](Status status) {
    summary.status = std::move(status);
    summary.solve_time_s = seconds_since(t0);
    return summary;
  };

  std::string error;
  if (!options.is_valid(&error))
    return finish({StatusCode::invalid_input, NanOrigin::none, 0, "options." + error});

  std::string notes;
  bool exact_hessian = options.hessian_approximation == "exact";
  if (exact_hessian && !nlp.has_hessian()) {
    exact_hessian = false;
    append_note(notes,
                "the NLP has no exact Hessian: hessian_approximation fell back to limited-memory");
  }
  summary.hessian_approximation = exact_hessian ? "exact" : "limited-memory";
  const bool warm_multipliers = options.warm_start && warm != nullptr;
  if (options.warm_start && warm == nullptr)
    append_note(notes, "warm_start without a warm point: cold start");

  ProblemData data;
  try {
    if (Status s = read_problem(nlp, exact_hessian, warm, warm_multipliers, data); !s.ok()) {
      return finish(std::move(s));
    }
  } catch (const std::exception& e) {
    return finish({StatusCode::invalid_input, NanOrigin::none, 0,
                   std::string("nlp: threw while reading the problem: ") + e.what()});
  }

  detail::TnlpSetup setup;
  setup.z_l = data.z_l;
  setup.z_u = data.z_u;
  setup.g_l = data.g_l;
  setup.g_u = data.g_u;
  setup.start = data.start;
  setup.warm_multipliers = warm_multipliers ? warm : nullptr;
  setup.exact_hessian = exact_hessian;
  setup.wall_limit_s = options.max_wall_time_s;
  setup.start_time = t0;
  setup.progress = options.progress;

  Ipopt::ApplicationReturnStatus rc = Ipopt::Internal_Error;
  Ipopt::SmartPtr<detail::NlpTnlp> tnlp = new detail::NlpTnlp(nlp, setup, summary.iteration_log);
  std::string ipopt_errors;
  {
    const std::lock_guard<std::mutex> lock(ipopt_mutex());
    // No console journal at print_level 0: nothing reaches stdout, not even the banner.
    Ipopt::SmartPtr<Ipopt::IpoptApplication> app =
        new Ipopt::IpoptApplication(options.print_level > 0, false);
    Ipopt::SmartPtr<detail::CaptureJournal> errors =
        new detail::CaptureJournal("ocplab_errors", 4096);
    errors->SetAllPrintLevels(Ipopt::J_STRONGWARNING);
    app->Jnlst()->AddJournal(Ipopt::GetRawPtr(errors));
    Ipopt::SmartPtr<detail::CaptureJournal> checker;
    if (options.derivative_test != "none") {
      checker = new detail::CaptureJournal("ocplab_derivative_test", 64 * 1024);
      checker->SetAllPrintLevels(Ipopt::J_NONE);
      checker->SetPrintLevel(Ipopt::J_NLP, Ipopt::J_WARNING);
      app->Jnlst()->AddJournal(Ipopt::GetRawPtr(checker));
    }
    if (!detail::apply_options(*app->Options(), options, summary.hessian_approximation,
                               warm_multipliers, *errors, &error)) {
      return finish(
          {StatusCode::invalid_input, NanOrigin::none, Ipopt::Invalid_Option, "options." + error});
    }
    // Initialize("") skips reading an ipopt.opt file from the working directory.
    rc = app->Initialize("");
    if (rc == Ipopt::Solve_Succeeded) {
      try {
        rc = app->OptimizeTNLP(Ipopt::GetRawPtr(tnlp));
      } catch (...) {
        rc = Ipopt::NonIpopt_Exception_Thrown;
      }
    }
    const Ipopt::SmartPtr<Ipopt::SolveStatistics> stats = app->Statistics();
    if (Ipopt::IsValid(stats)) {
      summary.iterations = stats->IterationCount();
      double dual_inf = 0, constr_viol = 0, compl_inf = 0, kkt_error = 0;
      stats->Infeasibilities(dual_inf, constr_viol, compl_inf, kkt_error);
      summary.dual_infeasibility = dual_inf;
      summary.complementarity = compl_inf;
      summary.kkt = std::max(dual_inf, compl_inf);
      if (std::isnan(dual_inf) || std::isnan(compl_inf))
        summary.kkt = std::numeric_limits<double>::quiet_NaN();
    }
    if (Ipopt::IsValid(checker)) {
      summary.derivative_test_errors = checker->derivative_errors();
      summary.derivative_test_output = checker->text();
    }
    ipopt_errors = errors->text();
  }
  if (tnlp->interrupted()) throw core::Interrupted{};  // Ipopt has returned and released its lock

  Status status = map_ipopt_status(static_cast<int>(rc));
  const detail::EvaluationFault& fault = tnlp->fault();
  if (rc == Ipopt::User_Requested_Stop && tnlp->timed_out()) {
    status.message = "User_Requested_Stop: wall-clock limit of " +
                     core::format_number(options.max_wall_time_s) + " s reached";
  }
  if (fault.count > 0 && !status.ok()) {
    std::string text = "first failed evaluation: " + fault.callback + " " + fault.reason + " (" +
                       std::to_string(fault.count) + " failed in total)";
    append_note(status.message, text);
    if (rc == Ipopt::Invalid_Number_Detected) {
      if (fault.threw) {
        status.code = StatusCode::internal_error;
      } else {
        status.nan_origin = fault.origin;
      }
    }
  }
  if (status.code == StatusCode::invalid_input || status.code == StatusCode::internal_error) {
    if (std::string line = condensed(ipopt_errors); !line.empty())
      append_note(status.message, "Ipopt: " + line);
  }
  if (options.derivative_test != "none" && summary.derivative_test_errors < 0) {
    append_note(notes, "the derivative checker reported no verdict");
  }

  summary.function_time_s = tnlp->function_time_s();
  summary.derivative_time_s = tnlp->derivative_time_s();
  summary.function_evaluations = tnlp->function_evaluations();
  summary.derivative_evaluations = tnlp->derivative_evaluations();

  if (tnlp->finalized()) {
    solution = tnlp->final_point();
    if (data.any_fixed && !recover_fixed_multipliers(nlp, data, solution)) {
      append_note(notes, "bound multipliers of fixed variables could not be recovered (left 0)");
    }
    // cost and c_max from the returned point, by our own evaluation.
    std::vector<double> g(static_cast<std::size_t>(data.m));
    double f = std::numeric_limits<double>::quiet_NaN();
    bool evaluated = false;
    try {
      evaluated = nlp.objective(solution.z, f) && (data.m == 0 || nlp.constraints(solution.z, g));
    } catch (...) {
      evaluated = false;
    }
    if (evaluated) {
      summary.cost = f;
      summary.c_max =
          max_constraint_violation(solution.z, data.z_l, data.z_u, g, data.g_l, data.g_u);
    }
  }

  if (status.code == StatusCode::success) {
    const bool finite = tnlp->finalized() && all_finite(solution.z) &&
                        all_finite(solution.lambda) && all_finite(solution.z_lower_multipliers) &&
                        all_finite(solution.z_upper_multipliers) && std::isfinite(summary.cost) &&
                        std::isfinite(summary.c_max) && std::isfinite(summary.kkt);
    if (!finite) {
      status.code = StatusCode::nan_detected;
      status.nan_origin = NanOrigin::model;
      append_note(status.message, "but the returned point, its cost, c_max or kkt is not finite");
    } else if (summary.c_max > options.constr_viol_tol) {
      status.code = StatusCode::acceptable;
      append_note(status.message, "but c_max " + core::format_number(summary.c_max) +
                                      " at the returned point exceeds constr_viol_tol " +
                                      core::format_number(options.constr_viol_tol));
    }
  }
  if (!notes.empty()) append_note(status.message, notes);
  return finish(std::move(status));
}

}  // namespace ocplab::backends
