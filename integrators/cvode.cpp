#include "integrators/cvode.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <exception>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <utility>

#include "core/validation.hpp"

namespace ocplab::integrators {

namespace {

using core::Status;
using core::StatusCode;

// Concatenation by appending (avoids GCC 12's false -Wrestrict on "literal" + std::string).
std::string cat(std::initializer_list<std::string_view> parts) {
  std::size_t length = 0;
  for (const std::string_view p : parts) length += p.size();
  std::string out;
  out.reserve(length);
  for (const std::string_view p : parts) out.append(p);
  return out;
}

struct FlagInfo {
  int flag;
  std::string_view name;
  StatusCode code;
  std::string_view meaning;
};

// cvode.h return flags (CVode, CVodeSet*, CVodeGet*).
constexpr std::array kCvodeFlags{
    FlagInfo{CV_SUCCESS, "CV_SUCCESS", StatusCode::success, "successful return"},
    FlagInfo{CV_TSTOP_RETURN, "CV_TSTOP_RETURN", StatusCode::success, "reached the stop time"},
    FlagInfo{CV_ROOT_RETURN, "CV_ROOT_RETURN", StatusCode::success, "found a root"},
    FlagInfo{CV_WARNING, "CV_WARNING", StatusCode::acceptable,
             "succeeded, but an unusual situation occurred"},
    FlagInfo{CV_TOO_MUCH_WORK, "CV_TOO_MUCH_WORK", StatusCode::integrator_failure,
             "took max_steps internal steps before reaching t_out"},
    FlagInfo{CV_TOO_MUCH_ACC, "CV_TOO_MUCH_ACC", StatusCode::integrator_failure,
             "could not satisfy the accuracy demanded by rtol/atol"},
    FlagInfo{CV_ERR_FAILURE, "CV_ERR_FAILURE", StatusCode::integrator_failure,
             "local error test failed repeatedly or with |h| = hmin"},
    FlagInfo{CV_CONV_FAILURE, "CV_CONV_FAILURE", StatusCode::integrator_failure,
             "Newton corrector failed to converge repeatedly or with |h| = hmin"},
    FlagInfo{CV_LINIT_FAIL, "CV_LINIT_FAIL", StatusCode::integrator_failure,
             "linear solver initialization failed"},
    FlagInfo{CV_LSETUP_FAIL, "CV_LSETUP_FAIL", StatusCode::integrator_failure,
             "linear solver setup (Jacobian or LU factorization) failed unrecoverably"},
    FlagInfo{CV_LSOLVE_FAIL, "CV_LSOLVE_FAIL", StatusCode::integrator_failure,
             "linear solve failed unrecoverably"},
    FlagInfo{CV_RHSFUNC_FAIL, "CV_RHSFUNC_FAIL", StatusCode::integrator_failure,
             "right-hand side failed unrecoverably"},
    FlagInfo{CV_FIRST_RHSFUNC_ERR, "CV_FIRST_RHSFUNC_ERR", StatusCode::integrator_failure,
             "right-hand side failed at its first call"},
    FlagInfo{CV_REPTD_RHSFUNC_ERR, "CV_REPTD_RHSFUNC_ERR", StatusCode::integrator_failure,
             "right-hand side failed recoverably too many times in one step"},
    FlagInfo{CV_UNREC_RHSFUNC_ERR, "CV_UNREC_RHSFUNC_ERR", StatusCode::integrator_failure,
             "right-hand side failed recoverably but no recovery was possible"},
    FlagInfo{CV_RTFUNC_FAIL, "CV_RTFUNC_FAIL", StatusCode::integrator_failure,
             "root function failed"},
    FlagInfo{CV_NLS_INIT_FAIL, "CV_NLS_INIT_FAIL", StatusCode::integrator_failure,
             "nonlinear solver initialization failed"},
    FlagInfo{CV_NLS_SETUP_FAIL, "CV_NLS_SETUP_FAIL", StatusCode::integrator_failure,
             "nonlinear solver setup failed"},
    FlagInfo{CV_CONSTR_FAIL, "CV_CONSTR_FAIL", StatusCode::integrator_failure,
             "inequality constraints could not be met"},
    FlagInfo{CV_NLS_FAIL, "CV_NLS_FAIL", StatusCode::integrator_failure,
             "nonlinear solver failed unrecoverably"},
    FlagInfo{CV_MEM_FAIL, "CV_MEM_FAIL", StatusCode::internal_error, "memory allocation failed"},
    FlagInfo{CV_MEM_NULL, "CV_MEM_NULL", StatusCode::internal_error, "cvode_mem is NULL"},
    FlagInfo{CV_ILL_INPUT, "CV_ILL_INPUT", StatusCode::invalid_input, "illegal input"},
    FlagInfo{CV_NO_MALLOC, "CV_NO_MALLOC", StatusCode::internal_error,
             "CVodeInit was not called"},
    FlagInfo{CV_BAD_K, "CV_BAD_K", StatusCode::invalid_input, "derivative order out of range"},
    FlagInfo{CV_BAD_T, "CV_BAD_T", StatusCode::invalid_input,
             "t is outside the last internal step"},
    FlagInfo{CV_BAD_DKY, "CV_BAD_DKY", StatusCode::invalid_input,
             "derivative output vector is NULL"},
    FlagInfo{CV_TOO_CLOSE, "CV_TOO_CLOSE", StatusCode::invalid_input,
             "t_out too close to t0 to start the integration"},
    FlagInfo{CV_VECTOROP_ERR, "CV_VECTOROP_ERR", StatusCode::internal_error,
             "a vector operation failed"},
    FlagInfo{CV_PROJ_MEM_NULL, "CV_PROJ_MEM_NULL", StatusCode::internal_error,
             "projection memory is NULL"},
    FlagInfo{CV_PROJFUNC_FAIL, "CV_PROJFUNC_FAIL", StatusCode::integrator_failure,
             "projection function failed unrecoverably"},
    FlagInfo{CV_REPTD_PROJFUNC_ERR, "CV_REPTD_PROJFUNC_ERR", StatusCode::integrator_failure,
             "projection function failed recoverably too many times in one step"},
    FlagInfo{CV_CONTEXT_ERR, "CV_CONTEXT_ERR", StatusCode::internal_error,
             "SUNContext is missing or invalid"},
    FlagInfo{CV_UNRECOGNIZED_ERR, "CV_UNRECOGNIZED_ERR", StatusCode::internal_error,
             "unrecognized CVODE error"},
};

// cvode_ls.h return flags (CVodeSetLinearSolver, CVodeSetJacFn, CVodeGetLastLinFlag).
constexpr std::array kCvlsFlags{
    FlagInfo{CVLS_SUCCESS, "CVLS_SUCCESS", StatusCode::success, "successful return"},
    FlagInfo{CVLS_MEM_NULL, "CVLS_MEM_NULL", StatusCode::internal_error, "cvode_mem is NULL"},
    FlagInfo{CVLS_LMEM_NULL, "CVLS_LMEM_NULL", StatusCode::internal_error,
             "linear solver interface not attached"},
    FlagInfo{CVLS_ILL_INPUT, "CVLS_ILL_INPUT", StatusCode::invalid_input,
             "incompatible linear solver, matrix or vector"},
    FlagInfo{CVLS_MEM_FAIL, "CVLS_MEM_FAIL", StatusCode::internal_error,
             "memory allocation failed"},
    FlagInfo{CVLS_PMEM_NULL, "CVLS_PMEM_NULL", StatusCode::internal_error,
             "preconditioner memory is NULL"},
    FlagInfo{CVLS_JACFUNC_UNRECVR, "CVLS_JACFUNC_UNRECVR", StatusCode::integrator_failure,
             "Jacobian function failed unrecoverably"},
    FlagInfo{CVLS_JACFUNC_RECVR, "CVLS_JACFUNC_RECVR", StatusCode::integrator_failure,
             "Jacobian function failed recoverably"},
    FlagInfo{CVLS_SUNMAT_FAIL, "CVLS_SUNMAT_FAIL", StatusCode::integrator_failure,
             "a SUNMatrix operation failed"},
    FlagInfo{CVLS_SUNLS_FAIL, "CVLS_SUNLS_FAIL", StatusCode::integrator_failure,
             "the linear solver failed (e.g. singular iteration matrix)"},
};

const FlagInfo* find_flag(int flag, CvodeFlagSource source) {
  const auto search = [flag](const auto& table) -> const FlagInfo* {
    for (const FlagInfo& info : table) {
      if (info.flag == flag) return &info;
    }
    return nullptr;
  };
  return source == CvodeFlagSource::cvode ? search(kCvodeFlags) : search(kCvlsFlags);
}

bool options_error(const CvodeOptions& o, std::string* field, std::string* what) {
  const auto fail = [&](const char* f, const std::string& w) {
    *field = f;
    *what = w;
    return true;
  };
  const auto got = [](std::string_view what, double v) {
    return cat({what, " (got ", core::format_number(v), ")"});
  };
  if (!std::isfinite(o.rtol) || !(o.rtol > 0.0)) {
    return fail("rtol", got("must be positive and finite", o.rtol));
  }
  if (!std::isfinite(o.atol) || !(o.atol >= 0.0)) {
    return fail("atol", got("must be non-negative and finite", o.atol));
  }
  if (o.max_steps <= 0) {
    return fail("max_steps", cat({"must be positive (got ", std::to_string(o.max_steps), ")"}));
  }
  if (!std::isfinite(o.max_step) || !(o.max_step >= 0.0)) {
    return fail("max_step", got("must be non-negative and finite (0 = unlimited)", o.max_step));
  }
  if (!std::isfinite(o.initial_step) || !(o.initial_step >= 0.0)) {
    return fail("initial_step",
                got("must be non-negative and finite (0 = CVODE's estimate)", o.initial_step));
  }
  if (o.max_step > 0.0 && o.initial_step > o.max_step) {
    return fail("initial_step",
                got(cat({"must not exceed max_step = ", core::format_number(o.max_step)}),
                    o.initial_step));
  }
  if (o.max_order < 1 || o.max_order > 5) {
    return fail("max_order",
                cat({"must be a BDF order in 1..5 (got ", std::to_string(o.max_order), ")"}));
  }
  return false;
}

// Copies a C string into a fixed buffer without allocating or throwing.
template <std::size_t N>
void copy_message(std::array<char, N>& buffer, const char* text) {
  std::snprintf(buffer.data(), buffer.size(), "%s", text != nullptr ? text : "");
}

}  // namespace

bool CvodeOptions::is_valid(std::string* error) const {
  std::string field;
  std::string what;
  if (!options_error(*this, &field, &what)) return true;
  if (error != nullptr) *error = cat({field, ": ", what});
  return false;
}

std::string_view cvode_flag_name(int flag, CvodeFlagSource source) {
  const FlagInfo* info = find_flag(flag, source);
  return info != nullptr ? info->name : std::string_view("UNKNOWN_FLAG");
}

core::Status status_from_cvode_flag(int flag, double t, std::string_view detail,
                                    CvodeFlagSource source) {
  Status status;
  status.native_code = flag;
  const FlagInfo* info = find_flag(flag, source);
  if (info != nullptr && info->code == StatusCode::success) return status;
  status.code = info != nullptr ? info->code : StatusCode::internal_error;
  if (info != nullptr) {
    status.message = cat({info->name, ": ", info->meaning});
  } else {
    status.message = cat({"UNKNOWN_FLAG ", std::to_string(flag), ": unrecognized ",
                          source == CvodeFlagSource::cvode ? "CVODE" : "CVLS", " return flag"});
  }
  status.message += ", t = ";
  status.message += core::format_number(t);
  if (!detail.empty()) {
    status.message += "; ";
    status.message += detail;
  }
  return status;
}

// ---------------------------------------------------------------------------------------------

struct Cvode::Impl {
  // What a user callback did wrong most recently; consulted only when CVode fails.
  enum class CallbackFault { none, rhs_nonfinite, jacobian_nonfinite, roots_nonfinite, exception };

  const OdeSystem* system = nullptr;
  CvodeOptions options;
  SUNContext context = nullptr;
  N_Vector y = nullptr;  // state at time t (CVode's yout)
  SUNMatrix jac_matrix = nullptr;
  SUNLinearSolver linear_solver = nullptr;
  void* mem = nullptr;
  int n = 0;
  int num_roots = 0;
  std::vector<int> root_info;  // CVodeGetRootInfo buffer, size num_roots

  double t = 0.0;
  bool ready = false;          // reset() called since the memory was built
  bool jacobian_probed = false;
  bool jacobian_provided = false;
  long steps_before_reset = 0;  // steps of previous reset segments (for total_steps)
  double seed_step = 0.0;       // the first step CVODE took after the last reset (0: none yet)
  bool seed_pending = false;    // seed_step not read yet for the current segment
  long user_jacobian_evals = 0;

  CallbackFault fault = CallbackFault::none;
  int fault_index = -1;  // first non-finite component
  double fault_t = 0.0;
  double fault_value = 0.0;
  std::array<char, 256> fault_what{};     // exception text: "OdeSystem::rhs threw: ..."
  std::array<char, 512> last_message{};   // last message of the SUNDIALS error handler

  Impl(const OdeSystem& sys, const CvodeOptions& opts) : system(&sys), options(opts) {
    if (SUNContext_Create(nullptr, &context) != 0 || context == nullptr) {
      throw std::runtime_error("Cvode: SUNContext_Create failed");
    }
    try {
      build();
    } catch (...) {
      free_memory();
      SUNContext_Free(&context);
      throw;
    }
  }

  ~Impl() {
    free_memory();
    if (context != nullptr) SUNContext_Free(&context);
  }

  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  void free_memory() {
    if (mem != nullptr) CVodeFree(&mem);
    if (linear_solver != nullptr) SUNLinSolFree(linear_solver);
    if (jac_matrix != nullptr) SUNMatDestroy(jac_matrix);
    if (y != nullptr) N_VDestroy(y);
    mem = nullptr;
    linear_solver = nullptr;
    jac_matrix = nullptr;
    y = nullptr;
    ready = false;
    jacobian_probed = false;
    jacobian_provided = false;
  }

  void check_setup(int flag, const char* call, CvodeFlagSource source = CvodeFlagSource::cvode) {
    if (flag == 0) return;
    const Status status = status_from_cvode_flag(flag, t, last_message.data(), source);
    throw std::runtime_error(cat({"Cvode: ", call, " failed: ", core::describe(status)}));
  }

  // Allocates everything for system->size(); CVodeInit with a zero state so reset() only needs
  // CVodeReInit.  On throw, the caller frees the partial allocation.
  void build() {
    const int size = system->size();
    if (size < 1) {
      throw core::ValidationError("system.size",
                                  cat({"must be at least 1 (got ", std::to_string(size), ")"}));
    }
    const int roots = system->num_roots();
    if (roots < 0) {
      throw core::ValidationError("system.num_roots",
                                  cat({"must be non-negative (got ", std::to_string(roots), ")"}));
    }
    n = size;
    num_roots = roots;
    root_info.assign(static_cast<std::size_t>(num_roots), 0);
    last_message[0] = '\0';

    y = N_VNew_Serial(n, context);
    if (y == nullptr) throw std::runtime_error("Cvode: N_VNew_Serial failed");
    N_VConst(0.0, y);
    jac_matrix = SUNDenseMatrix(n, n, context);
    if (jac_matrix == nullptr) throw std::runtime_error("Cvode: SUNDenseMatrix failed");
    linear_solver = SUNLinSol_Dense(y, jac_matrix, context);
    if (linear_solver == nullptr) throw std::runtime_error("Cvode: SUNLinSol_Dense failed");
    mem = CVodeCreate(CV_BDF, context);
    if (mem == nullptr) throw std::runtime_error("Cvode: CVodeCreate failed");

    check_setup(CVodeSetErrHandlerFn(mem, &Impl::error_handler, this), "CVodeSetErrHandlerFn");
    check_setup(CVodeSetUserData(mem, this), "CVodeSetUserData");
    check_setup(CVodeSetMaxOrd(mem, options.max_order), "CVodeSetMaxOrd");
    check_setup(CVodeInit(mem, &Impl::rhs_callback, 0.0, y), "CVodeInit");
    check_setup(CVodeSStolerances(mem, options.rtol, options.atol), "CVodeSStolerances");
    check_setup(CVodeSetMaxNumSteps(mem, options.max_steps), "CVodeSetMaxNumSteps");
    check_setup(CVodeSetMaxStep(mem, options.max_step), "CVodeSetMaxStep");
    check_setup(CVodeSetInitStep(mem, options.initial_step), "CVodeSetInitStep");
    check_setup(CVodeSetLinearSolver(mem, linear_solver, jac_matrix), "CVodeSetLinearSolver",
                CvodeFlagSource::cvls);
    if (num_roots > 0) {
      check_setup(CVodeRootInit(mem, num_roots, &Impl::roots_callback), "CVodeRootInit");
      check_setup(CVodeSetNoInactiveRootWarn(mem), "CVodeSetNoInactiveRootWarn");
      std::vector<int> direction(static_cast<std::size_t>(num_roots), 0);
      system->root_directions(direction);
      for (std::size_t i = 0; i < direction.size(); ++i) {
        if (direction[i] < -1 || direction[i] > 1) {
          throw core::ValidationError(cat({"system.root_directions[", std::to_string(i), "]"}),
                                      cat({"must be -1, 0 or 1 (got ", std::to_string(direction[i]), ")"}));
        }
      }
      check_setup(CVodeSetRootDirection(mem, direction.data()), "CVodeSetRootDirection");
    }
  }

  Eigen::Map<Eigen::MatrixXd> matrix_view(SUNMatrix m) const {
    return {SUNDenseMatrix_Data(m), n, n};
  }

  void record_fault(CallbackFault kind, double time, std::span<const double> values) noexcept {
    fault = kind;
    fault_t = time;
    fault_index = -1;
    for (std::size_t i = 0; i < values.size(); ++i) {
      if (!std::isfinite(values[i])) {
        fault_index = static_cast<int>(i);
        fault_value = values[i];
        break;
      }
    }
  }

  void record_exception(const char* where, const char* what) noexcept {
    fault = CallbackFault::exception;
    std::snprintf(fault_what.data(), fault_what.size(), "OdeSystem::%s threw: %s", where,
                  what != nullptr ? what : "");
  }

  // SUNDIALS callbacks: never let an exception cross into C.  Return 0 = ok, > 0 = recoverable
  // (CVODE retries with a smaller step), < 0 = unrecoverable.
  static int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      const auto n = static_cast<std::size_t>(self->n);
      const std::span<const double> x(N_VGetArrayPointer(y), n);
      const std::span<double> xdot(N_VGetArrayPointer(ydot), n);
      if (!self->system->rhs(t, x, xdot)) return 1;
      for (const double v : xdot) {
        if (!std::isfinite(v)) {
          self->record_fault(CallbackFault::rhs_nonfinite, t, xdot);
          return -1;
        }
      }
      return 0;
    } catch (const std::exception& e) {
      self->record_exception("rhs", e.what());
    } catch (...) {
      self->record_exception("rhs", "unknown exception");
    }
    return -1;
  }

  static int jacobian_callback(sunrealtype t, N_Vector y, N_Vector /*fy*/, SUNMatrix jac,
                               void* user_data, N_Vector /*tmp1*/, N_Vector /*tmp2*/,
                               N_Vector /*tmp3*/) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      const auto n = static_cast<std::size_t>(self->n);
      const std::span<const double> x(N_VGetArrayPointer(y), n);
      Eigen::Map<Eigen::MatrixXd> j = self->matrix_view(jac);
      if (!self->system->jacobian(t, x, j)) return 1;
      ++self->user_jacobian_evals;
      if (!j.allFinite()) {
        self->record_fault(CallbackFault::jacobian_nonfinite, t,
                           std::span<const double>(j.data(), static_cast<std::size_t>(j.size())));
        return -1;
      }
      return 0;
    } catch (const std::exception& e) {
      self->record_exception("jacobian", e.what());
    } catch (...) {
      self->record_exception("jacobian", "unknown exception");
    }
    return -1;
  }

  static int roots_callback(sunrealtype t, N_Vector y, sunrealtype* gout, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    try {
      const auto n = static_cast<std::size_t>(self->n);
      const std::span<const double> x(N_VGetArrayPointer(y), n);
      const std::span<double> g(gout, static_cast<std::size_t>(self->num_roots));
      self->system->roots(t, x, g);
      for (const double v : g) {
        if (!std::isfinite(v)) {
          self->record_fault(CallbackFault::roots_nonfinite, t, g);
          return -1;
        }
      }
      return 0;
    } catch (const std::exception& e) {
      self->record_exception("roots", e.what());
    } catch (...) {
      self->record_exception("roots", "unknown exception");
    }
    return -1;
  }

  // Replaces CVODE's default handler (which prints to stderr); keeps the last message.
  static void error_handler(int /*error_code*/, const char* /*module*/, const char* function,
                            char* msg, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    std::snprintf(self->last_message.data(), self->last_message.size(), "%s: %s",
                  function != nullptr ? function : "CVODE", msg != nullptr ? msg : "");
  }

  // The status of a failed CVode call: callback faults take precedence over the flag table.
  Status failure_status(int flag, double t_reached) const {
    std::string detail = last_message.data();
    if (flag == CV_LSETUP_FAIL || flag == CV_LSOLVE_FAIL) {
      long ls_flag = 0;
      if (CVodeGetLastLinFlag(mem, &ls_flag) == CVLS_SUCCESS && ls_flag != 0) {
        if (!detail.empty()) detail += "; ";
        detail += "linear solver flag ";
        detail += std::to_string(ls_flag);
        if (ls_flag < 0) {
          detail += " (";
          detail += cvode_flag_name(static_cast<int>(ls_flag), CvodeFlagSource::cvls);
          detail += ")";
        }
      }
    }
    Status status = status_from_cvode_flag(flag, t_reached, detail);
    if (status.ok()) {
      // A failing callback always makes CVode fail; treat a success here as inconsistent.
      status.code = StatusCode::internal_error;
    }
    const auto prefix = [&status](std::string_view text) {
      status.message = cat({text, "; ", status.message});
    };
    switch (fault) {
      case CallbackFault::none:
        break;
      case CallbackFault::exception:
        status.code = StatusCode::internal_error;
        prefix(fault_what.data());
        break;
      case CallbackFault::rhs_nonfinite:
      case CallbackFault::jacobian_nonfinite:
      case CallbackFault::roots_nonfinite: {
        status.code = StatusCode::nan_detected;
        status.nan_origin = fault == CallbackFault::jacobian_nonfinite ? core::NanOrigin::derivative
                                                                       : core::NanOrigin::model;
        const char* what = fault == CallbackFault::rhs_nonfinite        ? "rhs returned xdot"
                           : fault == CallbackFault::jacobian_nonfinite ? "jacobian returned J"
                                                                        : "roots returned g";
        std::string where;
        if (fault == CallbackFault::jacobian_nonfinite && fault_index >= 0) {
          where = cat({"(", std::to_string(fault_index % n), ", ", std::to_string(fault_index / n), ")"});
        } else {
          where = cat({"[", std::to_string(fault_index), "]"});
        }
        prefix(cat({"OdeSystem::", what, where, " = ", core::format_number(fault_value), " at t = ",
                    core::format_number(fault_t)}));
        break;
      }
    }
    return status;
  }

  long cvode_steps() const {
    long steps = 0;
    if (mem != nullptr) CVodeGetNumSteps(mem, &steps);
    return steps;
  }
};

// ---------------------------------------------------------------------------------------------

Cvode::Cvode(const OdeSystem& system, const CvodeOptions& options) {
  std::string field;
  std::string what;
  if (options_error(options, &field, &what)) throw core::ValidationError(field, what);
  impl_ = std::make_unique<Impl>(system, options);
}

Cvode::~Cvode() = default;
Cvode::Cvode(Cvode&&) noexcept = default;
Cvode& Cvode::operator=(Cvode&&) noexcept = default;

void Cvode::resize(const OdeSystem& system) {
  Impl& s = *impl_;
  s.steps_before_reset += s.ready ? s.cvode_steps() : 0;
  s.seed_step = 0.0;
  s.free_memory();
  s.system = &system;
  try {
    s.build();
  } catch (...) {
    s.free_memory();
    throw;
  }
}

void Cvode::reset(double t0, std::span<const double> x0) {
  Impl& s = *impl_;
  if (s.mem == nullptr) {
    throw std::runtime_error("Cvode::reset: no CVODE memory (a previous resize() failed)");
  }
  const int size = s.system->size();
  if (size != s.n) {
    throw core::ValidationError("system.size", cat({"changed from ", std::to_string(s.n), " to ",
                                                    std::to_string(size), "; call resize() first"}));
  }
  if (s.system->num_roots() != s.num_roots) {
    throw core::ValidationError("system.num_roots",
                                cat({"changed from ", std::to_string(s.num_roots), " to ",
                                     std::to_string(s.system->num_roots()), "; call resize() first"}));
  }
  if (x0.size() != static_cast<std::size_t>(s.n)) {
    throw core::ValidationError("x0", cat({"has size ", std::to_string(x0.size()),
                                           ", the system has size ", std::to_string(s.n)}));
  }
  // Field names are only built on failure: reset() does not allocate on the good path.
  if (!std::isfinite(t0)) core::require_finite("t0", t0);
  for (std::size_t i = 0; i < x0.size(); ++i) {
    if (!std::isfinite(x0[i])) core::require_finite(cat({"x0[", std::to_string(i), "]"}), x0[i]);
  }

  if (s.ready) s.steps_before_reset += s.cvode_steps();
  s.ready = false;
  double* y = N_VGetArrayPointer(s.y);
  std::copy(x0.begin(), x0.end(), y);
  s.t = t0;
  s.last_message[0] = '\0';
  s.check_setup(CVodeReInit(s.mem, t0, s.y), "CVodeReInit");
  if (s.options.initial_step == 0.0 && s.options.seed_initial_step) {
    s.check_setup(CVodeSetInitStep(s.mem, s.seed_step), "CVodeSetInitStep");
  }
  s.seed_pending = true;
  s.user_jacobian_evals = 0;

  if (!s.jacobian_probed) {
    s.jacobian_provided = false;
    if (s.options.use_jacobian) {
      Eigen::Map<Eigen::MatrixXd> j = s.matrix_view(s.jac_matrix);
      j.setZero();
      s.jacobian_provided = s.system->jacobian(t0, x0, j);
    }
    s.check_setup(CVodeSetJacFn(s.mem, s.jacobian_provided ? &Impl::jacobian_callback : nullptr),
                  "CVodeSetJacFn", CvodeFlagSource::cvls);
    s.jacobian_probed = true;
  }
  s.ready = true;
}

CvodeResult Cvode::advance(double t_out, std::span<double> x_out, double t_stop) {
  Impl& s = *impl_;
  CvodeResult result;
  result.t = s.t;
  const auto invalid = [&result](std::string message) {
    result.status.code = core::StatusCode::invalid_input;
    result.status.message = std::move(message);
    return result;
  };
  if (!s.ready) return invalid("Cvode::advance: call reset() first");
  if (x_out.size() != static_cast<std::size_t>(s.n)) {
    return invalid(cat({"x_out: has size ", std::to_string(x_out.size()),
                        ", the system has size ", std::to_string(s.n)}));
  }
  if (!std::isfinite(t_out)) {
    return invalid(cat({"t_out: must be finite (got ", core::format_number(t_out), ")"}));
  }
  if (t_out < s.t) {
    return invalid(cat({"t_out: ", core::format_number(t_out), " is before the current time ",
                        core::format_number(s.t), " (only forward integration)"}));
  }

  const double* y = N_VGetArrayPointer(s.y);
  // CVODE's own "too close" threshold (CV_TOO_CLOSE on the first call), with an absolute floor
  // of 2 eps (time in seconds) because CVODE's sign test (tstop - t)(t_out - t) underflows for
  // intervals below ~1e-154: treat as no motion.
  const double round =
      std::numeric_limits<double>::epsilon() * std::max({std::abs(s.t), std::abs(t_out), 1.0});
  if (t_out - s.t <= 2.0 * round) {
    std::copy(y, y + s.n, x_out.begin());
    s.t = t_out;
    result.t = t_out;
    return result;
  }

  s.fault = Impl::CallbackFault::none;
  s.last_message[0] = '\0';
  const long steps_before = s.cvode_steps();

  // Only set the stop time when t_out lies beyond CVODE's internal time; after a root return
  // the internal time may already be past t_out, and CVODE then interpolates within its last
  // step (setting a stop time behind the current time would be CV_ILL_INPUT).
  double t_internal = s.t;
  CVodeGetCurrentTime(s.mem, &t_internal);
  int flag = CV_SUCCESS;
  const double stop = std::isfinite(t_stop) ? std::max(t_out, t_stop) : t_out;
  if (stop > t_internal) flag = CVodeSetStopTime(s.mem, stop);
  double t_reached = s.t;
  if (flag == CV_SUCCESS) flag = CVode(s.mem, t_out, s.y, &t_reached, CV_NORMAL);

  result.steps = s.cvode_steps() - steps_before;
  if (s.seed_pending && s.cvode_steps() > 0) {
    double h0 = 0.0;
    if (CVodeGetActualInitStep(s.mem, &h0) == CV_SUCCESS && std::isfinite(h0) && h0 > 0.0) s.seed_step = h0;
    s.seed_pending = false;
  }
  std::copy(y, y + s.n, x_out.begin());
  if (std::isfinite(t_reached)) s.t = t_reached;
  result.t = s.t;

  if (flag < 0 || s.fault != Impl::CallbackFault::none) {
    result.status = s.failure_status(flag, s.t);
    return result;
  }
  result.status = status_from_cvode_flag(flag, s.t, s.last_message.data());
  for (const double v : x_out) {
    if (!std::isfinite(v)) {
      result.status.code = core::StatusCode::nan_detected;
      result.status.nan_origin = core::NanOrigin::model;
      result.status.message = cat({"state became non-finite at t = ", core::format_number(s.t)});
      return result;
    }
  }
  if (flag == CV_ROOT_RETURN && s.num_roots > 0) {
    CVodeGetRootInfo(s.mem, s.root_info.data());
    for (int i = 0; i < s.num_roots; ++i) {
      const int direction = s.root_info[static_cast<std::size_t>(i)];
      if (direction != 0) {
        result.roots_found.push_back(i);
        result.root_directions.push_back(direction);
      }
    }
  }
  return result;
}

double Cvode::time() const { return impl_->t; }

long Cvode::total_steps() const {
  return impl_->steps_before_reset + (impl_->ready ? impl_->cvode_steps() : 0);
}

CvodeStats Cvode::stats() const {
  const Impl& s = *impl_;
  CvodeStats st;
  if (s.mem == nullptr || !s.ready) return st;
  CVodeGetNumSteps(s.mem, &st.steps);
  CVodeGetNumRhsEvals(s.mem, &st.rhs_evals);
  CVodeGetNumLinRhsEvals(s.mem, &st.dq_rhs_evals);
  CVodeGetNumJacEvals(s.mem, &st.jacobian_evals);
  st.user_jacobian_evals = s.user_jacobian_evals;
  CVodeGetNumLinSolvSetups(s.mem, &st.linear_solver_setups);
  CVodeGetNumErrTestFails(s.mem, &st.error_test_fails);
  CVodeGetNumNonlinSolvConvFails(s.mem, &st.nonlinear_conv_fails);
  CVodeGetNumGEvals(s.mem, &st.root_evals);
  CVodeGetLastOrder(s.mem, &st.last_order);
  CVodeGetLastStep(s.mem, &st.last_step);
  return st;
}

int Cvode::size() const { return impl_->n; }

const CvodeOptions& Cvode::options() const { return impl_->options; }

}  // namespace ocplab::integrators
