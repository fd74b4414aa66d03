#pragma once
// RAII wrapper of SUNDIALS CVODE (BDF, Newton iteration, dense direct linear solver).
//
// Call order: construct -> reset(t0, x0) -> advance(t1) -> advance(t2) ... ; call reset() again
// after any discontinuity of the right-hand side (new control input, payload attached) and after
// a failure; call resize() and then reset() when the state dimension changes.
//
// The OdeSystem passed to the constructor / resize() is not owned and must outlive the Cvode
// object (or the next resize()).  Time is in the system's unit (seconds in ocplab); only forward
// integration (t_out >= time()) is supported.
#include <Eigen/Core>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/status.hpp"

namespace ocplab::integrators {

struct CvodeOptions {
  double rtol = 1e-8;         // relative tolerance, > 0
  double atol = 1e-10;        // absolute tolerance (same for every component), >= 0
  long max_steps = 100000;    // internal steps per advance() call (CVodeSetMaxNumSteps), > 0
  double max_step = 0.0;      // largest internal step, 0 = unlimited
  double initial_step = 0.0;  // first internal step after reset(), 0 = CVODE's estimate
                              // (or the seed below)
  // After a reset() following an integrated segment (and initial_step 0), start with the
  // first step CVODE took in that segment instead of its own estimate: a plant restarted at
  // every command change meets the same kind of transient each time, and the estimate's
  // guess from the local second derivative is often too large (error-test failures).
  bool seed_initial_step = true;
  int max_order = 5;          // BDF order 1..5
  bool use_jacobian = true;   // use OdeSystem::jacobian if it provides one, else CVODE's
                              // difference quotients

  // Ceres-style check: returns false and sets *error (if non-null) to
  // "<field>: <what is wrong> (got <value>)" naming the first bad field.
  [[nodiscard]] bool is_valid(std::string* error) const;
};

// The right-hand side CVODE integrates: xdot = f(t, x), x of fixed dimension size().
class OdeSystem {
 public:
  virtual ~OdeSystem() = default;
  virtual int size() const = 0;
  // xdot = f(t, x); xdot.size() == x.size() == size().  Return false if f cannot be evaluated at
  // x (CVODE then retries with a smaller step).  A non-finite xdot is detected by the wrapper
  // and stops the integration with nan_detected (origin model) without retrying.  Exceptions
  // thrown here (and by jacobian/roots) are caught and reported as internal_error.
  virtual bool rhs(double t, std::span<const double> x, std::span<double> xdot) const = 0;
  // Dense Jacobian df/dx into J (size x size, zeroed before the call; J maps CVODE's column-major
  // storage, no copy).  Return false if not provided (default).  Whether a Jacobian is provided
  // is decided once, by a probe call at (t0, x0) in the first reset() after construction or
  // resize(); a later false is a recoverable failure (CVODE retries).  A non-finite entry stops
  // the integration with nan_detected (origin derivative).
  virtual bool jacobian(double /*t*/, std::span<const double> /*x*/,
                        Eigen::Ref<Eigen::MatrixXd> /*J*/) const {
    return false;
  }
  // Event functions g_i(t, x), i < num_roots(); CVODE locates their sign changes (CVodeRootInit).
  // num_roots() must stay constant between resize() calls.  A non-finite g_i stops the
  // integration with nan_detected (origin model).
  virtual int num_roots() const { return 0; }
  virtual void roots(double /*t*/, std::span<const double> /*x*/, std::span<double> /*g*/) const {}
  // Which crossings of g_i are reported (CVodeSetRootDirection): direction[i] = -1 only
  // decreasing, +1 only increasing, 0 both (the default; direction arrives zero-filled).  Read
  // once when the memory is built (construction / resize()); values outside {-1, 0, 1} throw
  // core::ValidationError("system.root_directions[i]", ...).
  virtual void root_directions(std::span<int> /*direction*/) const {}
};

struct CvodeResult {
  core::Status status;            // success (also when stopped at a root), or the mapped failure
  double t = 0.0;                 // time reached (== t_out on success without root)
  std::vector<int> roots_found;   // indices of the g_i that crossed zero at t (empty if none)
  std::vector<int> root_directions;  // parallel to roots_found: +1 g_i increasing, -1 decreasing
  long steps = 0;                 // internal steps taken in this call
};

// Cumulative counters since the last reset() (CVODE resets its counters on CVodeReInit).
struct CvodeStats {
  long steps = 0;                  // internal steps
  long rhs_evals = 0;              // f evaluations by the integrator (excluding Jacobian DQ)
  long dq_rhs_evals = 0;           // f evaluations spent on difference-quotient Jacobians
  long jacobian_evals = 0;         // Jacobian evaluations (user-provided or difference quotient)
  long user_jacobian_evals = 0;    // successful OdeSystem::jacobian calls by CVODE
  long linear_solver_setups = 0;
  long error_test_fails = 0;
  long nonlinear_conv_fails = 0;
  long root_evals = 0;             // g evaluations
  int last_order = 0;
  double last_step = 0.0;
};

// Which CVODE function family produced a flag: CVode*/CVodeSet* (cvode.h) or the linear solver
// interface CVodeSetLinearSolver/CVodeSetJacFn/CVodeGetLastLinFlag (cvode_ls.h).  The two
// families reuse the same negative numbers with different meanings.
enum class CvodeFlagSource { cvode, cvls };

// The explicit table from a CVODE / CVLS return flag to the ocplab status:
// CV_SUCCESS, CV_TSTOP_RETURN, CV_ROOT_RETURN -> success (empty message); CV_WARNING ->
// acceptable; integration failures -> integrator_failure; bad input (CV_ILL_INPUT, CV_BAD_T,
// CV_TOO_CLOSE, ...) -> invalid_input; memory/usage errors and unknown flags -> internal_error.
// native_code = flag; for non-success the message is "<FLAG_NAME>: <meaning>, t = <t>" followed
// by "; <detail>" when detail is non-empty.  Never allocates for success.
core::Status status_from_cvode_flag(int flag, double t, std::string_view detail = {},
                                    CvodeFlagSource source = CvodeFlagSource::cvode);
// "CV_CONV_FAILURE", "CVLS_SUNLS_FAIL", or "UNKNOWN_FLAG" for a flag outside the table.
std::string_view cvode_flag_name(int flag, CvodeFlagSource source = CvodeFlagSource::cvode);

// Non-copyable, movable (a moved-from Cvode may only be destroyed or assigned to).  Owns the
// SUNContext, state N_Vector, dense SUNMatrix, dense SUNLinearSolver and cvode_mem.
// Not thread-safe; one Cvode per thread.
class Cvode {
 public:
  // Allocates all CVODE memory for system.size().  Throws core::ValidationError on bad options
  // (field named as in CvodeOptions::is_valid) or system.size() < 1 / num_roots() < 0, and
  // std::runtime_error if SUNDIALS cannot allocate.
  explicit Cvode(const OdeSystem& system, const CvodeOptions& options = {});
  ~Cvode();
  Cvode(const Cvode&) = delete;
  Cvode& operator=(const Cvode&) = delete;
  Cvode(Cvode&&) noexcept;
  Cvode& operator=(Cvode&&) noexcept;

  // (Re)starts the integration at (t0, x0) with a fresh BDF history (CVodeReInit), clears any
  // previous failure and the stats.  Throws core::ValidationError("x0", ...) on a size mismatch
  // with system.size(), ("x0[i]", ...) on a non-finite component, ("t0", ...) on non-finite t0,
  // ("system.size", ...) if the system's size changed without resize(); a rejected reset()
  // leaves the integrator unchanged.  Exceptions from the Jacobian probe (first reset() after
  // construction / resize()) propagate.  Does not allocate except on that first call.
  // A root function that is exactly zero at t0 is inactive until it moves away from zero, so a
  // reset exactly on the event surface does not report the same event again.
  void reset(double t0, std::span<const double> x0);

  // Integrates from time() to t_out (CV_NORMAL with CVodeSetStopTime(t_out), so f is never
  // evaluated beyond t_out).  Stops early at a root (roots_found filled, status success).
  // x_out (size system.size()) receives the state at result.t — also on failure, where it is
  // the last state CVODE reached.  t_out - time() <= 2 eps max(|t_out|, |time()|, 1) counts as
  // zero length: returns the current state with steps = 0 and result.t = t_out.
  // t_out < time(), non-finite t_out, wrong x_out size or no prior reset() return invalid_input
  // without touching CVODE or x_out.  After a failure, reset() before continuing (continuing
  // after CV_TOO_MUCH_WORK is allowed and spends another max_steps).  Allocates only for a
  // failure message and when a root is found (the result vectors).
  // t_stop > t_out: the right-hand side stays as it is until t_stop, so CVODE may step past
  // t_out (up to t_stop) and interpolate x_out there, keeping its step size (an output point:
  // the next advance continues from CVODE's internal time).
  CvodeResult advance(double t_out, std::span<double> x_out, double t_stop = 0.0);

  // Rebuilds all CVODE memory for a system of a different size (or a different object).  Options
  // are kept; reset() must be called before the next advance().  Same exceptions as the
  // constructor.
  void resize(const OdeSystem& system);

  // All accessors require a not moved-from object.
  [[nodiscard]] double time() const;       // time of the last reset()/advance() result
  [[nodiscard]] long total_steps() const;  // internal steps since construction (all resets)
  [[nodiscard]] CvodeStats stats() const;  // counters since the last reset()
  [[nodiscard]] int size() const;          // state dimension the memory is built for
  [[nodiscard]] const CvodeOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace ocplab::integrators
