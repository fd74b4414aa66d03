#include "integrators/cvode.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/validation.hpp"
#include "tests/support/allocation_counter.hpp"

namespace ocplab::integrators {
namespace {

using core::NanOrigin;
using core::StatusCode;

// xdot = -k x (one state).
class Decay : public OdeSystem {
 public:
  explicit Decay(double k) : k_(k) {}
  int size() const override { return 1; }
  bool rhs(double /*t*/, std::span<const double> x, std::span<double> xdot) const override {
    xdot[0] = -k_ * x[0];
    return true;
  }

 private:
  double k_;
};

// x'' = -w^2 x as [x, v].
class Oscillator : public OdeSystem {
 public:
  explicit Oscillator(double w) : w_(w) {}
  int size() const override { return 2; }
  bool rhs(double /*t*/, std::span<const double> x, std::span<double> xdot) const override {
    xdot[0] = x[1];
    xdot[1] = -w_ * w_ * x[0];
    return true;
  }

 private:
  double w_;
};

// Stiff linear system x1' = -1000 x1 + x2, x2' = -x2, x3' = -0.5 x3 + x2; optional Jacobian.
class StiffLinear : public OdeSystem {
 public:
  explicit StiffLinear(bool provide_jacobian) : provide_jacobian_(provide_jacobian) {}
  int size() const override { return 3; }
  bool rhs(double /*t*/, std::span<const double> x, std::span<double> xdot) const override {
    xdot[0] = -1000.0 * x[0] + x[1];
    xdot[1] = -x[1];
    xdot[2] = -0.5 * x[2] + x[1];
    return true;
  }
  bool jacobian(double /*t*/, std::span<const double> /*x*/,
                Eigen::Ref<Eigen::MatrixXd> j) const override {
    ++jacobian_calls;
    if (!provide_jacobian_) return false;
    j.setZero();
    j(0, 0) = -1000.0;
    j(0, 1) = 1.0;
    j(1, 1) = -1.0;
    j(2, 2) = -0.5;
    j(2, 1) = 1.0;
    return true;
  }
  // Closed form from x(0) = (a, b, c).
  static std::vector<double> exact(double t, double a, double b, double c) {
    const double p = b / 999.0;  // particular solution of x1 driven by b e^{-t}
    const double q = b / 0.5;    // x3: c3' = -0.5 c3 + b e^{-t} -> particular -2 b e^{-t}
    return {(a - p) * std::exp(-1000.0 * t) + p * std::exp(-t), b * std::exp(-t),
            (c + q) * std::exp(-0.5 * t) - q * std::exp(-t)};
  }
  mutable long jacobian_calls = 0;

 private:
  bool provide_jacobian_;
};

// Ball falling under gravity; root g_0 = z (height).
class FallingBall : public OdeSystem {
 public:
  static constexpr double kGravity = 9.81;
  int size() const override { return 2; }
  bool rhs(double /*t*/, std::span<const double> x, std::span<double> xdot) const override {
    xdot[0] = x[1];
    xdot[1] = -kGravity;
    return true;
  }
  int num_roots() const override { return 1; }
  void roots(double /*t*/, std::span<const double> x, std::span<double> g) const override {
    g[0] = x[0];
  }
};

// Decay whose right-hand side misbehaves on request.
class Faulty : public OdeSystem {
 public:
  enum class Mode { ok, nan_after, false_after_calls, throw_after };
  int size() const override { return 2; }
  bool rhs(double t, std::span<const double> x, std::span<double> xdot) const override {
    ++calls;
    xdot[0] = -x[0];
    xdot[1] = -2.0 * x[1];
    switch (mode) {
      case Mode::ok:
        break;
      case Mode::nan_after:
        if (t > switch_time) xdot[1] = std::numeric_limits<double>::quiet_NaN();
        break;
      case Mode::false_after_calls:
        if (calls > switch_calls) return false;
        break;
      case Mode::throw_after:
        if (t > switch_time) throw std::runtime_error("model exploded");
        break;
    }
    return true;
  }
  Mode mode = Mode::ok;
  double switch_time = 0.5;
  long switch_calls = 20;
  mutable long calls = 0;
};

CvodeOptions tight() {
  CvodeOptions o;
  o.rtol = 1e-11;
  o.atol = 1e-13;
  return o;
}

// ---------------------------------------------------------------------------------------------

TEST(CvodeFlagTable, MapsEveryCvodeFlag) {
  struct Expected {
    int flag;
    const char* name;
    StatusCode code;
  };
  const std::vector<Expected> expected = {
      {CV_SUCCESS, "CV_SUCCESS", StatusCode::success},
      {CV_TSTOP_RETURN, "CV_TSTOP_RETURN", StatusCode::success},
      {CV_ROOT_RETURN, "CV_ROOT_RETURN", StatusCode::success},
      {CV_WARNING, "CV_WARNING", StatusCode::acceptable},
      {CV_TOO_MUCH_WORK, "CV_TOO_MUCH_WORK", StatusCode::integrator_failure},
      {CV_TOO_MUCH_ACC, "CV_TOO_MUCH_ACC", StatusCode::integrator_failure},
      {CV_ERR_FAILURE, "CV_ERR_FAILURE", StatusCode::integrator_failure},
      {CV_CONV_FAILURE, "CV_CONV_FAILURE", StatusCode::integrator_failure},
      {CV_LINIT_FAIL, "CV_LINIT_FAIL", StatusCode::integrator_failure},
      {CV_LSETUP_FAIL, "CV_LSETUP_FAIL", StatusCode::integrator_failure},
      {CV_LSOLVE_FAIL, "CV_LSOLVE_FAIL", StatusCode::integrator_failure},
      {CV_RHSFUNC_FAIL, "CV_RHSFUNC_FAIL", StatusCode::integrator_failure},
      {CV_FIRST_RHSFUNC_ERR, "CV_FIRST_RHSFUNC_ERR", StatusCode::integrator_failure},
      {CV_REPTD_RHSFUNC_ERR, "CV_REPTD_RHSFUNC_ERR", StatusCode::integrator_failure},
      {CV_UNREC_RHSFUNC_ERR, "CV_UNREC_RHSFUNC_ERR", StatusCode::integrator_failure},
      {CV_RTFUNC_FAIL, "CV_RTFUNC_FAIL", StatusCode::integrator_failure},
      {CV_NLS_INIT_FAIL, "CV_NLS_INIT_FAIL", StatusCode::integrator_failure},
      {CV_NLS_SETUP_FAIL, "CV_NLS_SETUP_FAIL", StatusCode::integrator_failure},
      {CV_CONSTR_FAIL, "CV_CONSTR_FAIL", StatusCode::integrator_failure},
      {CV_NLS_FAIL, "CV_NLS_FAIL", StatusCode::integrator_failure},
      {CV_MEM_FAIL, "CV_MEM_FAIL", StatusCode::internal_error},
      {CV_MEM_NULL, "CV_MEM_NULL", StatusCode::internal_error},
      {CV_ILL_INPUT, "CV_ILL_INPUT", StatusCode::invalid_input},
      {CV_NO_MALLOC, "CV_NO_MALLOC", StatusCode::internal_error},
      {CV_BAD_K, "CV_BAD_K", StatusCode::invalid_input},
      {CV_BAD_T, "CV_BAD_T", StatusCode::invalid_input},
      {CV_BAD_DKY, "CV_BAD_DKY", StatusCode::invalid_input},
      {CV_TOO_CLOSE, "CV_TOO_CLOSE", StatusCode::invalid_input},
      {CV_VECTOROP_ERR, "CV_VECTOROP_ERR", StatusCode::internal_error},
      {CV_PROJ_MEM_NULL, "CV_PROJ_MEM_NULL", StatusCode::internal_error},
      {CV_PROJFUNC_FAIL, "CV_PROJFUNC_FAIL", StatusCode::integrator_failure},
      {CV_REPTD_PROJFUNC_ERR, "CV_REPTD_PROJFUNC_ERR", StatusCode::integrator_failure},
      {CV_CONTEXT_ERR, "CV_CONTEXT_ERR", StatusCode::internal_error},
      {CV_UNRECOGNIZED_ERR, "CV_UNRECOGNIZED_ERR", StatusCode::internal_error},
  };
  for (const Expected& e : expected) {
    SCOPED_TRACE(e.name);
    const core::Status s = status_from_cvode_flag(e.flag, 1.5, "detail text");
    EXPECT_EQ(s.code, e.code);
    EXPECT_EQ(s.native_code, e.flag);
    EXPECT_EQ(cvode_flag_name(e.flag), e.name);
    // The table's names agree with SUNDIALS' own where 6.4.1 has one ("NONE" for CV_WARNING,
    // CV_CONSTR_FAIL, CV_VECTOROP_ERR, CV_CONTEXT_ERR, CV_UNRECOGNIZED_ERR; it misspells
    // CV_NLS_SETUP_FAIL as "CV_NLS_SETUPT_FAIL").  The returned string is malloc'd.
    char* sundials_name = CVodeGetReturnFlagName(e.flag);
    const std::string theirs(sundials_name);
    std::free(sundials_name);
    if (theirs != "NONE" && e.flag != CV_NLS_SETUP_FAIL) {
      EXPECT_EQ(theirs, e.name);
    }
    if (e.code == StatusCode::success) {
      EXPECT_TRUE(s.message.empty());
    } else {
      EXPECT_EQ(s.message.rfind(std::string(e.name) + ": ", 0), 0u) << s.message;
      EXPECT_NE(s.message.find(", t = 1.5; detail text"), std::string::npos) << s.message;
    }
  }
}

TEST(CvodeFlagTable, MapsEveryCvlsFlag) {
  const std::vector<std::pair<int, StatusCode>> expected = {
      {CVLS_SUCCESS, StatusCode::success},
      {CVLS_MEM_NULL, StatusCode::internal_error},
      {CVLS_LMEM_NULL, StatusCode::internal_error},
      {CVLS_ILL_INPUT, StatusCode::invalid_input},
      {CVLS_MEM_FAIL, StatusCode::internal_error},
      {CVLS_PMEM_NULL, StatusCode::internal_error},
      {CVLS_JACFUNC_UNRECVR, StatusCode::integrator_failure},
      {CVLS_JACFUNC_RECVR, StatusCode::integrator_failure},
      {CVLS_SUNMAT_FAIL, StatusCode::integrator_failure},
      {CVLS_SUNLS_FAIL, StatusCode::integrator_failure},
  };
  for (const auto& [flag, code] : expected) {
    char* sundials_name = CVodeGetLinReturnFlagName(flag);  // malloc'd by SUNDIALS
    const std::string name(sundials_name);
    std::free(sundials_name);
    SCOPED_TRACE(name);
    EXPECT_EQ(status_from_cvode_flag(flag, 0.0, {}, CvodeFlagSource::cvls).code, code);
    EXPECT_EQ(cvode_flag_name(flag, CvodeFlagSource::cvls), name);
  }
}

TEST(CvodeFlagTable, UnknownFlagIsInternalErrorNeverSuccess) {
  for (const int flag : {12345, 3, -33, -98, -100}) {
    const core::Status s = status_from_cvode_flag(flag, 2.0);
    EXPECT_EQ(s.code, StatusCode::internal_error) << flag;
    EXPECT_EQ(s.native_code, flag);
    EXPECT_NE(s.message.find("UNKNOWN_FLAG " + std::to_string(flag)), std::string::npos);
    EXPECT_EQ(cvode_flag_name(flag), "UNKNOWN_FLAG");
  }
  EXPECT_EQ(status_from_cvode_flag(-10, 0.0, {}, CvodeFlagSource::cvls).code,
            StatusCode::internal_error);
}

// ---------------------------------------------------------------------------------------------

TEST(CvodeOptions, DefaultsAreValid) {
  std::string error = "untouched";
  EXPECT_TRUE(CvodeOptions{}.is_valid(&error));
  EXPECT_TRUE(CvodeOptions{}.is_valid(nullptr));
}

TEST(CvodeOptions, BadOptionsNameTheField) {
  struct Case {
    CvodeOptions options;
    const char* field;
  };
  std::vector<Case> cases;
  auto add = [&cases](const char* field, auto mutate) {
    CvodeOptions o;
    mutate(o);
    cases.push_back({o, field});
  };
  add("rtol", [](CvodeOptions& o) { o.rtol = 0.0; });
  add("rtol", [](CvodeOptions& o) { o.rtol = -1e-6; });
  add("rtol", [](CvodeOptions& o) { o.rtol = std::numeric_limits<double>::infinity(); });
  add("atol", [](CvodeOptions& o) { o.atol = std::numeric_limits<double>::quiet_NaN(); });
  add("atol", [](CvodeOptions& o) { o.atol = -1.0; });
  add("max_order", [](CvodeOptions& o) { o.max_order = 7; });
  add("max_order", [](CvodeOptions& o) { o.max_order = 0; });
  add("max_steps", [](CvodeOptions& o) { o.max_steps = 0; });
  add("max_step", [](CvodeOptions& o) { o.max_step = -0.1; });
  add("initial_step", [](CvodeOptions& o) { o.initial_step = std::numeric_limits<double>::quiet_NaN(); });
  add("initial_step", [](CvodeOptions& o) {
    o.max_step = 0.1;
    o.initial_step = 0.2;
  });
  const Decay decay(1.0);
  for (const Case& c : cases) {
    SCOPED_TRACE(c.field);
    std::string error;
    EXPECT_FALSE(c.options.is_valid(&error));
    EXPECT_EQ(error.rfind(std::string(c.field) + ": ", 0), 0u) << error;
    try {
      Cvode cvode(decay, c.options);
      ADD_FAILURE() << "constructor accepted bad options";
    } catch (const core::ValidationError& e) {
      EXPECT_EQ(e.field(), c.field);
      EXPECT_EQ(std::string(e.what()), error);
    }
  }
}

TEST(Cvode, RejectsBadInitialState) {
  const Oscillator osc(1.0);
  Cvode cvode(osc);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<double> bad = {1.0, nan};
  try {
    cvode.reset(0.0, bad);
    ADD_FAILURE() << "accepted NaN x0";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "x0[1]");
    EXPECT_NE(std::string(e.what()).find("x0[1]: must be finite"), std::string::npos) << e.what();
  }
  const std::vector<double> inf = {std::numeric_limits<double>::infinity(), 0.0};
  EXPECT_THROW(cvode.reset(0.0, inf), core::ValidationError);
  const std::vector<double> wrong_size = {1.0, 2.0, 3.0};
  try {
    cvode.reset(0.0, wrong_size);
    ADD_FAILURE() << "accepted wrong size";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "x0");
  }
  const std::vector<double> good = {1.0, 0.0};
  try {
    cvode.reset(nan, good);
    ADD_FAILURE() << "accepted NaN t0";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "t0");
  }
  // Never successfully reset: advance() refuses until a good reset().
  std::vector<double> x(2);
  EXPECT_EQ(cvode.advance(1.0, x).status.code, StatusCode::invalid_input);
  cvode.reset(0.0, good);
  EXPECT_TRUE(cvode.advance(1.0, x).status.ok());
}

TEST(Cvode, AdvanceBeforeResetAndBadArgumentsAreInvalidInput) {
  const Decay decay(1.0);
  Cvode cvode(decay);
  std::vector<double> x(1);
  EXPECT_EQ(cvode.advance(1.0, x).status.code, StatusCode::invalid_input);
  const std::vector<double> x0 = {1.0};
  cvode.reset(1.0, x0);
  const CvodeResult backwards = cvode.advance(0.5, x);
  EXPECT_EQ(backwards.status.code, StatusCode::invalid_input);
  EXPECT_NE(backwards.status.message.find("t_out"), std::string::npos);
  EXPECT_EQ(cvode.advance(std::numeric_limits<double>::quiet_NaN(), x).status.code,
            StatusCode::invalid_input);
  std::vector<double> wrong(2);
  EXPECT_EQ(cvode.advance(2.0, wrong).status.code, StatusCode::invalid_input);
  // None of the above disturbed the integration.
  const CvodeResult r = cvode.advance(2.0, x);
  ASSERT_TRUE(r.status.ok()) << core::describe(r.status);
  EXPECT_NEAR(x[0], std::exp(-1.0), 1e-7);
}

TEST(Cvode, ZeroLengthAdvanceReturnsCurrentState) {
  const Decay decay(1.0);
  Cvode cvode(decay);
  const std::vector<double> x0 = {3.0};
  cvode.reset(0.25, x0);
  std::vector<double> x(1, 0.0);
  const CvodeResult r = cvode.advance(0.25, x);
  EXPECT_EQ(r.status.code, StatusCode::success);
  EXPECT_EQ(r.t, 0.25);
  EXPECT_EQ(r.steps, 0);
  EXPECT_EQ(x[0], 3.0);
  // Also after some integration.
  ASSERT_TRUE(cvode.advance(1.0, x).status.ok());
  const double x1 = x[0];
  const CvodeResult again = cvode.advance(1.0, x);
  EXPECT_TRUE(again.status.ok());
  EXPECT_EQ(again.steps, 0);
  EXPECT_EQ(x[0], x1);
}

TEST(Cvode, ExponentialDecayMatchesClosedForm) {
  const double k = 2.0;
  const Decay decay(k);
  Cvode cvode(decay, tight());
  const std::vector<double> x0 = {1.5};
  cvode.reset(0.0, x0);
  std::vector<double> x(1);
  for (int i = 1; i <= 20; ++i) {
    const double t = 0.1 * i;
    const CvodeResult r = cvode.advance(t, x);
    ASSERT_EQ(r.status.code, StatusCode::success) << core::describe(r.status);
    EXPECT_EQ(r.t, t);  // the stop time is hit exactly, never overshot
    EXPECT_EQ(cvode.time(), t);
    EXPECT_TRUE(r.roots_found.empty());
    EXPECT_NEAR(x[0], 1.5 * std::exp(-k * t), 1e-9) << "t = " << t;
  }
  EXPECT_GT(cvode.total_steps(), 0);
  EXPECT_EQ(cvode.total_steps(), cvode.stats().steps);
}

TEST(Cvode, HarmonicOscillatorMatchesClosedForm) {
  const double w = 2.0;
  const Oscillator osc(w);
  Cvode cvode(osc, tight());
  const std::vector<double> x0 = {1.0, 0.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  for (int i = 1; i <= 10; ++i) {
    const double t = 1.0 * i;
    const CvodeResult r = cvode.advance(t, x);
    ASSERT_EQ(r.status.code, StatusCode::success) << core::describe(r.status);
    EXPECT_NEAR(x[0], std::cos(w * t), 1e-8) << "t = " << t;
    EXPECT_NEAR(x[1], -w * std::sin(w * t), 2e-8) << "t = " << t;
  }
}

TEST(Cvode, StiffLinearSameAnswerWithAndWithoutJacobian) {
  const double a = 1.0, b = 2.0, c = -1.0;
  const std::vector<double> x0 = {a, b, c};
  const StiffLinear with_jac(true);
  const StiffLinear without_jac(false);
  const StiffLinear jac_disabled(true);
  CvodeOptions disabled = tight();
  disabled.use_jacobian = false;

  Cvode cv_with(with_jac, tight());
  Cvode cv_without(without_jac, tight());
  Cvode cv_disabled(jac_disabled, disabled);
  for (Cvode* cv : {&cv_with, &cv_without, &cv_disabled}) cv->reset(0.0, x0);

  std::vector<double> xw(3), xo(3), xd(3);
  for (const double t : {0.001, 0.01, 0.1, 1.0, 3.0}) {
    ASSERT_TRUE(cv_with.advance(t, xw).status.ok());
    ASSERT_TRUE(cv_without.advance(t, xo).status.ok());
    ASSERT_TRUE(cv_disabled.advance(t, xd).status.ok());
    const std::vector<double> ex = StiffLinear::exact(t, a, b, c);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(xw[i], ex[i], 1e-8) << "t = " << t << " i = " << i;
      EXPECT_NEAR(xo[i], xw[i], 1e-8) << "t = " << t << " i = " << i;
      EXPECT_NEAR(xd[i], xw[i], 1e-8) << "t = " << t << " i = " << i;
    }
  }
  const CvodeStats sw = cv_with.stats();
  const CvodeStats so = cv_without.stats();
  const CvodeStats sd = cv_disabled.stats();
  EXPECT_GT(sw.user_jacobian_evals, 0);
  EXPECT_EQ(sw.dq_rhs_evals, 0);  // no difference quotients when the Jacobian is provided
  EXPECT_EQ(so.user_jacobian_evals, 0);
  EXPECT_GT(so.dq_rhs_evals, 0);
  EXPECT_EQ(sd.user_jacobian_evals, 0);
  EXPECT_GT(sd.dq_rhs_evals, 0);
  EXPECT_EQ(jac_disabled.jacobian_calls, 0);  // use_jacobian = false: never even probed
  EXPECT_EQ(without_jac.jacobian_calls, 1);   // probed once at the first reset, then DQ
  EXPECT_GT(with_jac.jacobian_calls, 1);
  // Stiffness: BDF with a Newton iteration takes far fewer steps than the explicit limit
  // (h < 2/1000 would need > 1500 steps over [0, 3]).
  EXPECT_LT(sw.steps, 1500);
}

TEST(Cvode, FallingBallRootAtAnalyticTimeThenContinueAfterReset) {
  const FallingBall ball;
  const double g = FallingBall::kGravity;
  const double z0 = 10.0;
  Cvode cvode(ball, tight());
  const std::vector<double> x0 = {z0, 0.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);

  const double t_hit = std::sqrt(2.0 * z0 / g);
  const CvodeResult first = cvode.advance(5.0, x);
  ASSERT_EQ(first.status.code, StatusCode::success) << core::describe(first.status);
  EXPECT_NEAR(first.t, t_hit, 1e-8);
  EXPECT_EQ(cvode.time(), first.t);
  ASSERT_EQ(first.roots_found, std::vector<int>{0});
  EXPECT_EQ(first.root_directions, std::vector<int>{-1});
  EXPECT_NEAR(x[0], 0.0, 1e-8);
  EXPECT_NEAR(x[1], -g * t_hit, 1e-7);

  // Bounce with restitution 0.5: restart exactly on the surface (z = 0, which CVODE treats as
  // an inactive root, so the same contact is not reported again) with reversed velocity.
  const double v_up = 0.5 * g * t_hit;
  const std::vector<double> bounced = {0.0, v_up};
  cvode.reset(first.t, bounced);
  const CvodeResult second = cvode.advance(5.0, x);
  ASSERT_EQ(second.status.code, StatusCode::success) << core::describe(second.status);
  ASSERT_EQ(second.roots_found, std::vector<int>{0});
  EXPECT_NEAR(second.t, first.t + 2.0 * v_up / g, 1e-8);
  EXPECT_NEAR(x[1], -v_up, 1e-7);

  // No more roots: a reset with the ball resting above ground integrates to t_out.
  const std::vector<double> thrown = {0.0, 20.0};
  cvode.reset(second.t, thrown);
  const double t_end = second.t + 1.0;
  const CvodeResult third = cvode.advance(t_end, x);
  ASSERT_EQ(third.status.code, StatusCode::success);
  EXPECT_TRUE(third.roots_found.empty());
  EXPECT_EQ(third.t, t_end);
  EXPECT_NEAR(x[0], 20.0 - 0.5 * g, 1e-8);
}

TEST(Cvode, ContinueAfterRootWithoutReset) {
  const FallingBall ball;
  const double g = FallingBall::kGravity;
  Cvode cvode(ball, tight());
  const std::vector<double> x0 = {1.0, 0.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  const CvodeResult hit = cvode.advance(2.0, x);
  ASSERT_EQ(hit.roots_found.size(), 1u);
  EXPECT_NEAR(hit.t, std::sqrt(2.0 / g), 1e-8);
  // The ball passes through the ground; the same crossing is not reported twice.
  const CvodeResult rest = cvode.advance(2.0, x);
  ASSERT_EQ(rest.status.code, StatusCode::success) << core::describe(rest.status);
  EXPECT_TRUE(rest.roots_found.empty());
  EXPECT_EQ(rest.t, 2.0);
  EXPECT_NEAR(x[0], 1.0 - 0.5 * g * 4.0, 1e-7);
}

// Ground contact reported only while falling.
class FallingBallDownOnly : public FallingBall {
 public:
  void root_directions(std::span<int> direction) const override { direction[0] = -1; }
};

TEST(Cvode, RestartJustPastTheSurfaceAndDirectionFilter) {
  // CVODE returns the state at (or just past) the crossing, so z can be slightly negative at
  // the root (observed: ~ -3e-13 with the default tolerances).  Restarting there with the
  // velocity reversed and both directions active reports a rising crossing right away.
  const double g = FallingBall::kGravity;
  const double v_up = 5.0;
  const std::vector<double> past_surface = {-1e-10, v_up};
  {
    const FallingBall ball;
    Cvode cvode(ball, tight());
    cvode.reset(1.0, past_surface);
    std::vector<double> x(2);
    const CvodeResult again = cvode.advance(5.0, x);
    ASSERT_EQ(again.roots_found, std::vector<int>{0});
    EXPECT_EQ(again.root_directions, std::vector<int>{1});
    EXPECT_NEAR(again.t - 1.0, 1e-10 / v_up, 1e-12);
  }
  // With direction -1 the rising crossing is ignored and the next impact is found.
  {
    const FallingBallDownOnly ball;
    Cvode cvode(ball, tight());
    cvode.reset(1.0, past_surface);  // the direction filter survives CVodeReInit
    std::vector<double> x(2);
    const CvodeResult next = cvode.advance(5.0, x);
    ASSERT_EQ(next.roots_found, std::vector<int>{0});
    EXPECT_EQ(next.root_directions, std::vector<int>{-1});
    EXPECT_NEAR(next.t - 1.0, 2.0 * v_up / g, 1e-8);
    // And again after a second reset.
    cvode.reset(1.0, past_surface);
    const CvodeResult twice = cvode.advance(5.0, x);
    ASSERT_EQ(twice.roots_found, std::vector<int>{0});
    EXPECT_NEAR(twice.t, next.t, 1e-12);
  }
}

TEST(Cvode, BadRootDirectionIsRejected) {
  class Bad : public FallingBall {
   public:
    void root_directions(std::span<int> direction) const override { direction[0] = 2; }
  } ball;
  try {
    Cvode cvode(ball);
    ADD_FAILURE() << "accepted root direction 2";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "system.root_directions[0]");
  }
}

TEST(Cvode, OutputTimeInsideTheLastStepAfterARoot) {
  // After a root return CVODE's internal time is usually past the root; a t_out between the
  // root and that internal time is served by interpolation (no stop time is set behind it).
  const FallingBall ball;
  const double g = FallingBall::kGravity;
  Cvode cvode(ball, tight());
  const std::vector<double> x0 = {1.0, 0.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  const CvodeResult hit = cvode.advance(2.0, x);
  ASSERT_EQ(hit.roots_found.size(), 1u);
  for (const double dt : {1e-9, 1e-6, 1e-4, 1e-2}) {
    const double t = hit.t + dt;
    const CvodeResult r = cvode.advance(t, x);
    ASSERT_EQ(r.status.code, StatusCode::success) << core::describe(r.status);
    EXPECT_EQ(r.t, t);
    EXPECT_NEAR(x[0], 1.0 - 0.5 * g * t * t, 1e-8) << "dt = " << dt;
  }
}

TEST(Cvode, TinyIntervalsAreZeroLength) {
  const Decay decay(1.0);
  Cvode cvode(decay);
  const std::vector<double> x0 = {1.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(1);
  const CvodeResult tiny = cvode.advance(1e-300, x);
  EXPECT_EQ(tiny.status.code, StatusCode::success) << core::describe(tiny.status);
  EXPECT_EQ(tiny.steps, 0);
  EXPECT_EQ(x[0], 1.0);
  const CvodeResult small = cvode.advance(1e-12, x);  // a real (short) integration
  EXPECT_EQ(small.status.code, StatusCode::success) << core::describe(small.status);
  EXPECT_GT(small.steps, 0);
  EXPECT_NEAR(x[0], 1.0 - 1e-12, 1e-15);
}

TEST(Cvode, TooFewStepsIsIntegratorFailureAndSilent) {
  const Oscillator osc(10.0);
  CvodeOptions o = tight();
  o.max_steps = 5;
  Cvode cvode(osc, o);
  const std::vector<double> x0 = {1.0, 0.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  ::testing::internal::CaptureStderr();
  const CvodeResult r = cvode.advance(10.0, x);
  const std::string printed = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(r.status.code, StatusCode::integrator_failure);
  EXPECT_EQ(r.status.native_code, CV_TOO_MUCH_WORK);
  EXPECT_EQ(r.status.message.rfind("CV_TOO_MUCH_WORK: ", 0), 0u) << r.status.message;
  EXPECT_NE(r.status.message.find("mxstep"), std::string::npos) << r.status.message;  // CVODE's text
  EXPECT_EQ(r.steps, 5);
  EXPECT_LT(r.t, 10.0);
  EXPECT_EQ(cvode.time(), r.t);
  EXPECT_TRUE(printed.empty()) << printed;
  // Continuing after CV_TOO_MUCH_WORK is allowed: another budget of max_steps.
  const double t_before = r.t;
  const CvodeResult more = cvode.advance(10.0, x);
  EXPECT_EQ(more.status.native_code, CV_TOO_MUCH_WORK);
  EXPECT_GT(more.t, t_before);
}

TEST(Cvode, NonFiniteRhsIsNanDetectedFromModel) {
  Faulty sys;
  sys.mode = Faulty::Mode::nan_after;
  Cvode cvode(sys);
  const std::vector<double> x0 = {1.0, 1.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  ::testing::internal::CaptureStderr();
  const CvodeResult r = cvode.advance(1.0, x);
  EXPECT_TRUE(::testing::internal::GetCapturedStderr().empty());
  EXPECT_EQ(r.status.code, StatusCode::nan_detected) << core::describe(r.status);
  EXPECT_EQ(r.status.nan_origin, NanOrigin::model);
  EXPECT_LT(r.status.native_code, 0);
  EXPECT_NE(r.status.message.find("xdot[1] = nan"), std::string::npos) << r.status.message;
  EXPECT_LE(r.t, 1.0);
  for (const double v : x) EXPECT_TRUE(std::isfinite(v));

  // The failure does not stick.
  sys.mode = Faulty::Mode::ok;
  cvode.reset(0.0, x0);
  const CvodeResult ok = cvode.advance(1.0, x);
  ASSERT_EQ(ok.status.code, StatusCode::success) << core::describe(ok.status);
  EXPECT_NEAR(x[0], std::exp(-1.0), 1e-6);
  EXPECT_NEAR(x[1], std::exp(-2.0), 1e-6);
}

TEST(Cvode, RhsReturningFalseRepeatedlyIsIntegratorFailure) {
  Faulty sys;
  sys.mode = Faulty::Mode::false_after_calls;
  Cvode cvode(sys);
  const std::vector<double> x0 = {1.0, 1.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  const CvodeResult r = cvode.advance(1.0, x);
  EXPECT_EQ(r.status.code, StatusCode::integrator_failure) << core::describe(r.status);
  EXPECT_EQ(r.status.native_code, CV_REPTD_RHSFUNC_ERR) << core::describe(r.status);
  EXPECT_EQ(r.status.message.rfind("CV_REPTD_RHSFUNC_ERR: ", 0), 0u) << r.status.message;

  // Failing at the very first call is CV_FIRST_RHSFUNC_ERR.
  sys.switch_calls = 0;
  sys.calls = 0;
  cvode.reset(0.0, x0);
  const CvodeResult first = cvode.advance(1.0, x);
  EXPECT_EQ(first.status.code, StatusCode::integrator_failure);
  EXPECT_EQ(first.status.native_code, CV_FIRST_RHSFUNC_ERR);

  sys.mode = Faulty::Mode::ok;
  cvode.reset(0.0, x0);
  EXPECT_EQ(cvode.advance(1.0, x).status.code, StatusCode::success);
}

TEST(Cvode, ExceptionInRhsDoesNotCrossCAndIsReported) {
  Faulty sys;
  sys.mode = Faulty::Mode::throw_after;
  Cvode cvode(sys);
  const std::vector<double> x0 = {1.0, 1.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  CvodeResult r;
  EXPECT_NO_THROW(r = cvode.advance(1.0, x));
  EXPECT_EQ(r.status.code, StatusCode::internal_error);
  EXPECT_NE(r.status.message.find("OdeSystem::rhs threw: model exploded"), std::string::npos)
      << r.status.message;
  sys.mode = Faulty::Mode::ok;
  cvode.reset(0.0, x0);
  EXPECT_EQ(cvode.advance(1.0, x).status.code, StatusCode::success);
}

TEST(Cvode, ResizeToDifferentDimension) {
  const Decay decay(1.0);
  const Oscillator osc(1.0);
  Cvode cvode(decay, tight());
  const std::vector<double> x1 = {2.0};
  cvode.reset(0.0, x1);
  std::vector<double> y1(1);
  ASSERT_TRUE(cvode.advance(1.0, y1).status.ok());
  EXPECT_NEAR(y1[0], 2.0 * std::exp(-1.0), 1e-9);
  const long steps_first = cvode.total_steps();

  cvode.resize(osc);
  EXPECT_EQ(cvode.size(), 2);
  std::vector<double> y2(2);
  EXPECT_EQ(cvode.advance(2.0, y2).status.code, StatusCode::invalid_input);  // reset first
  const std::vector<double> x2 = {0.0, 1.0};
  cvode.reset(1.0, x2);
  ASSERT_TRUE(cvode.advance(2.0, y2).status.ok());
  EXPECT_NEAR(y2[0], std::sin(1.0), 1e-8);
  EXPECT_NEAR(y2[1], std::cos(1.0), 1e-8);
  EXPECT_GT(cvode.total_steps(), steps_first);  // total_steps accumulates across resize

  cvode.resize(decay);
  cvode.reset(0.0, x1);
  ASSERT_TRUE(cvode.advance(1.0, y1).status.ok());
  EXPECT_NEAR(y1[0], 2.0 * std::exp(-1.0), 1e-9);
}

TEST(Cvode, SystemSizeChangeWithoutResizeIsRejected) {
  class Growing : public OdeSystem {
   public:
    int size() const override { return n; }
    bool rhs(double, std::span<const double>, std::span<double> xdot) const override {
      for (double& v : xdot) v = 0.0;
      return true;
    }
    int n = 1;
  } sys;
  Cvode cvode(sys);
  sys.n = 2;
  const std::vector<double> x0 = {1.0, 2.0};
  try {
    cvode.reset(0.0, x0);
    ADD_FAILURE() << "accepted a size change without resize()";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "system.size");
  }
  cvode.resize(sys);
  cvode.reset(0.0, x0);
  std::vector<double> x(2);
  EXPECT_TRUE(cvode.advance(1.0, x).status.ok());
  EXPECT_EQ(x[1], 2.0);
}

TEST(Cvode, MovedIntegratorKeepsWorking) {
  const Decay decay(1.0);
  Cvode a(decay, tight());
  const std::vector<double> x0 = {1.0};
  a.reset(0.0, x0);
  std::vector<double> x(1);
  ASSERT_TRUE(a.advance(0.5, x).status.ok());
  Cvode b(std::move(a));  // callbacks keep pointing at the (heap) implementation
  ASSERT_TRUE(b.advance(1.0, x).status.ok());
  EXPECT_NEAR(x[0], std::exp(-1.0), 1e-9);
  Cvode c(decay);
  c = std::move(b);
  ASSERT_TRUE(c.advance(1.5, x).status.ok());
  EXPECT_NEAR(x[0], std::exp(-1.5), 1e-9);
}

TEST(Cvode, AdvanceDoesNotAllocate) {
  OCPLAB_SKIP_WITHOUT_ALLOCATION_COUNTING();
  const StiffLinear sys(true);
  Cvode cvode(sys);
  const std::vector<double> x0 = {1.0, 2.0, 3.0};
  cvode.reset(0.0, x0);
  std::vector<double> x(3);
  ASSERT_TRUE(cvode.advance(0.01, x).status.ok());  // warm-up outside the counted region
  long allocations = 0;
  bool ok = true;
  {
    const ocplab::testing::AllocationScope scope;
    for (int i = 2; i <= 100; ++i) ok = ok && cvode.advance(0.01 * i, x).status.ok();
    cvode.reset(1.0, x0);  // reset() after the first one does not allocate either
    ok = ok && cvode.advance(1.5, x).status.ok();
    allocations = scope.count();
  }
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0);
}

}  // namespace
}  // namespace ocplab::integrators
