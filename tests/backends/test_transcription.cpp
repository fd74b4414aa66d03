// Tests of the transcriptions (backends/transcription): multiple shooting (RK4)
// and Hermite-Simpson collocation of free-flyer OCPs into sparse NLPs.
#include "backends/transcription/transcription.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "core/costs.hpp"
#include "core/manifold.hpp"
#include "core/transcription_kind.hpp"
#include "core/validation.hpp"
#include "integrators/rk4.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/costs.hpp"
#include "problems/freeflyer/freeflyer_model.hpp"
#include "tests/support/nlp_check.hpp"

namespace ocplab::backends::transcription {
namespace {

/// The transcriptions whose variables are the states and inputs of every knot (single
/// shooting condenses the states out, so these layout checks do not apply to it).
const std::vector<std::string> kFullSpace = {"multiple_shooting", "collocation"};

using problems::freeflyer::FreeFlyerModel;

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTolerance = 1e-6;
constexpr int kNx = FreeFlyerModel::kNx;

// ---------------------------------------------------------------------------
// Problems.

/// A user path constraint (two rows, both <= 0):
///   g0 = v_x^2 + v_y^2 - 0.16                  (a planar speed limit)
///   g1 = u_0 u_1 + q_w v_z + 0.5 u_0 v_x - 1   (couples input, attitude and velocity:
///                                                u-u, x-x and x-u Hessian terms)
class SpeedLimit : public core::FunctionBase<SpeedLimit> {
 public:
  SpeedLimit(int nx, int nu) : nx_(nx), nu_(nu) {}
  [[nodiscard]] int nx() const override { return nx_; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int size() const override { return 2; }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*ref*/, std::span<T> g) const {
    g[0] = x[3] * x[3] + x[4] * x[4] - 0.16;
    g[1] = u[0] * u[1] + x[6] * x[5] + 0.5 * u[0] * x[3] - 1.0;
  }

 private:
  int nx_;
  int nu_;
};

/// A nonlinear user cost residual (the thesis's residuals are linear in x and u, so
/// this one exercises the second-order term 2 sum_i w_i r_i d2 r_i of the exact
/// cost Hessian):  r0 = sin(p_x) v_y + 0.3 q_x q_y,  r1 = q_x u_0 + w_z^2.
class NonlinearResidual : public core::FunctionBase<NonlinearResidual> {
 public:
  explicit NonlinearResidual(int nu) : nu_(nu) {}
  [[nodiscard]] int nx() const override { return kNx; }
  [[nodiscard]] int nu() const override { return nu_; }
  [[nodiscard]] int size() const override { return 2; }

  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*ref*/, std::span<T> r) const {
    using std::sin;
    using ad::sin;
    r[0] = sin(x[0]) * x[4] + 0.3 * x[7] * x[8];
    r[1] = x[7] * u[0] + x[12] * x[12];
  }

 private:
  int nu_;
};

enum class CostSet { lqr_raw, lqr_dtheta, nmpc };

std::string cost_name(CostSet c) {
  switch (c) {
    case CostSet::lqr_raw:
      return "lqr_raw";
    case CostSet::lqr_dtheta:
      return "lqr_dtheta";
    case CostSet::nmpc:
      return "nmpc";
  }
  return "?";
}

Eigen::Vector4d unit_quaternion(double w, double x, double y, double z) { return Eigen::Vector4d(w, x, y, z).normalized(); }

/// The trajectory of RK4 (default options, one step per dt) from x0 under the inputs u.
core::Trajectory simulate(const core::Ocp& ocp, const Eigen::VectorXd& x0, const Eigen::MatrixXd& u) {
  integrators::Rk4 rk4(ocp.model());
  core::Trajectory t;
  const int n = ocp.horizon();
  t.x.resize(ocp.nx(), n + 1);
  t.u = u;
  t.x.col(0) = x0;
  Eigen::VectorXd next(ocp.nx());
  for (int k = 0; k < n; ++k) {
    rk4.step(t.x.col(k), u.col(k), ocp.parameters(), ocp.time_steps()[static_cast<std::size_t>(k)], next);
    t.x.col(k + 1) = next;
  }
  for (int k = 0; k <= n; ++k) t.t.push_back(ocp.time_at(k));
  return t;
}

struct Problem {
  std::shared_ptr<const core::Model> model;
  std::unique_ptr<core::Ocp> ocp;
  core::Trajectory nominal;  // RK4 from the initial state under smooth inputs
  int obstacle_row = -1;     // index of the obstacle among the path constraints' rows of a stage
  double barrier_radius = 0.0;
};

Eigen::VectorXd initial_state() {
  Eigen::VectorXd x0(kNx);
  x0 << 0.0, 0.0, 0.0, 0.3, 0.1, -0.05, 0.0, 0.0, 0.0, 0.0, 0.1, -0.2, 0.3;
  x0.segment<4>(6) = unit_quaternion(1.0, 0.1, -0.05, 0.2);
  return x0;
}

/// A free-flyer OCP ("single" or "formation") with the given costs, state and
/// input bounds, a goal on p and v (and q: imposed as 3 Delta Theta rows), one
/// sphere obstacle next to the nominal end point and the SpeedLimit path
/// constraint on stages 1..N; optionally also the NonlinearResidual as stage and
/// terminal cost.
Problem make_freeflyer_problem(const std::string& configuration, int horizon, CostSet costs,
                               bool with_user_cost = false, bool quaternion_goal = false) {
  const problems::freeflyer::RigidAssembly a = problems::freeflyer::configuration_by_name(configuration);
  auto model = std::make_shared<FreeFlyerModel>(FreeFlyerModel::for_assembly(a));
  Problem p;
  p.model = model;
  p.ocp = std::make_unique<core::Ocp>(model, model->parameters(a), horizon, 0.1);
  core::Ocp& ocp = *p.ocp;
  const int nu = ocp.nu();
  const Eigen::VectorXd x0 = initial_state();
  ocp.set_initial_state(x0);

  Eigen::MatrixXd u(nu, horizon);
  for (int k = 0; k < horizon; ++k) {
    for (int i = 0; i < nu; ++i) u(i, k) = 0.4 * std::sin(0.7 * i + 0.3 * k + 0.2);
  }
  p.nominal = simulate(ocp, x0, u);

  Eigen::VectorXd x_ref = Eigen::VectorXd::Zero(kNx);
  x_ref.head<3>() << 1.0, 0.5, -0.2;
  x_ref.segment<3>(3) << 0.1, 0.0, 0.05;
  x_ref.segment<4>(6) = unit_quaternion(0.9, 0.1, 0.3, -0.2);
  ocp.set_state_reference(x_ref);
  ocp.set_input_reference(Eigen::VectorXd::Constant(nu, 0.05));

  switch (costs) {
    case CostSet::lqr_raw:
      problems::freeflyer::add_lqr_tracking_cost(ocp, 10.0, 5.0, 0.1, 10.0, core::AttitudeResidual::raw);
      break;
    case CostSet::lqr_dtheta:
      problems::freeflyer::add_lqr_tracking_cost(ocp, 10.0, 5.0, 0.1, 10.0, core::AttitudeResidual::dtheta);
      break;
    case CostSet::nmpc:
      problems::freeflyer::add_nmpc_cost(ocp, 20.0, 8.0, 0.5, 50.0, 30.0);
      break;
  }

  if (with_user_cost) {
    auto r = std::make_shared<NonlinearResidual>(nu);
    ocp.add_stage_cost({"user", r, Eigen::Vector2d(3.0, 2.0)});
    ocp.add_terminal_cost({"user_terminal", r, Eigen::Vector2d(4.0, 1.0)});
  }

  Eigen::VectorXd xl(kNx), xu(kNx);
  xl << -5, -5, -5, -2, -2, -2, -1, -1, -1, -1, -3, -3, -3;
  xu = -xl;
  ocp.set_state_bounds(xl, xu);
  ocp.set_input_bounds(Eigen::VectorXd::Constant(nu, -1.5), Eigen::VectorXd::Constant(nu, 1.5));

  std::vector<bool> mask(kNx, false);
  for (int i = 0; i < (quaternion_goal ? 10 : 6); ++i) mask[static_cast<std::size_t>(i)] = true;
  ocp.set_goal(p.nominal.x.col(horizon), mask);

  // The obstacle's barrier surface passes just beside the nominal end point
  // (5% of its radius outside), so the constraint is nearly active there.
  core::SphereObstacle obstacle;
  obstacle.radius = 0.06;
  obstacle.margin = 0.02;
  obstacle.clearance = 0.02;
  p.barrier_radius = obstacle.barrier_radius();
  obstacle.center = p.nominal.x.col(horizon).head<3>() + Eigen::Vector3d(0.0, 0.0, 1.05 * p.barrier_radius);
  ocp.add_obstacle(obstacle, "p");
  p.obstacle_row = 0;
  ocp.add_path_constraint({"speed", std::make_shared<SpeedLimit>(kNx, nu), core::StageRange{false, true, true}});
  ocp.validate();
  return p;
}

/// Number of (nx + nu)-strided points in z (MS: the N + 1 knots; collocation:
/// the 2N + 1 knots and midpoints).
int num_points(int nz, int nx, int nu) { return (nz - nx) / (nx + nu) + 1; }

/// z near the nominal trajectory: packed, perturbed, quaternions renormalized per point.
std::vector<double> random_point(const Transcription& t, const Problem& p, std::mt19937& rng, double noise) {
  std::vector<double> z = t.pack(p.nominal);
  std::normal_distribution<double> n(0.0, noise);
  for (double& v : z) v += n(rng);
  const int nx = p.ocp->nx(), nu = p.ocp->nu();
  const std::vector<int> quats = p.model->quaternion_offsets();
  for (int j = 0; j < num_points(static_cast<int>(z.size()), nx, nu); ++j) {
    Eigen::Map<Eigen::VectorXd> x(z.data() + j * (nx + nu), nx);
    core::normalize_quaternions(x, quats);
  }
  return z;
}

std::vector<double> random_multipliers(int ng, std::mt19937& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  std::vector<double> l(static_cast<std::size_t>(ng));
  for (double& v : l) v = n(rng);
  return l;
}

/// Constraint values at z.
std::vector<double> constraint_values(Transcription& t, std::span<const double> z) {
  std::vector<double> g(static_cast<std::size_t>(t.num_constraints()));
  EXPECT_TRUE(t.constraints(z, g));
  return g;
}

/// Rows per stage before that stage's path constraints: nx (MS) or 2 nx (collocation).
int defect_rows(const std::string& name, int nx) { return name == "collocation" ? 2 * nx : nx; }

/// First row of stage k (defects of interval k, then its path constraints).
int stage_row(const std::string& name, const core::Ocp& ocp, int path_rows, int k) {
  const int d = defect_rows(name, ocp.nx());
  return k * d + std::max(0, k - 1) * path_rows;  // stage 0 has no path constraints here
}

/// First path-constraint row of stage k >= 1 (after the defects of interval k, if k < N).
int path_row(const std::string& name, const core::Ocp& ocp, int path_rows, int k) {
  return stage_row(name, ocp, path_rows, k) + (k < ocp.horizon() ? defect_rows(name, ocp.nx()) : 0);
}

// ---------------------------------------------------------------------------
// 1. Derivatives against finite differences.

struct DerivativeCase {
  std::string transcription;
  std::string configuration;
  int horizon;
  CostSet costs;
  bool user_cost = false;        // add the NonlinearResidual cost
  bool quaternion_goal = false;  // the goal also masks q
};

void PrintTo(const DerivativeCase& c, std::ostream* os) {
  *os << c.transcription << "/" << c.configuration << "/N=" << c.horizon << "/" << cost_name(c.costs)
      << (c.user_cost ? "+user" : "") << (c.quaternion_goal ? "+qgoal" : "");
}

std::string case_name(const ::testing::TestParamInfo<DerivativeCase>& info) {
  return info.param.transcription + "_" + info.param.configuration + "_" + cost_name(info.param.costs) +
         (info.param.user_cost ? "_user" : "") + (info.param.quaternion_goal ? "_qgoal" : "");
}

class TranscriptionDerivatives : public ::testing::TestWithParam<DerivativeCase> {};

TEST_P(TranscriptionDerivatives, GradientJacobianAndHessianMatchFiniteDifferences) {
  const DerivativeCase& c = GetParam();
  const Problem p = make_freeflyer_problem(c.configuration, c.horizon, c.costs, c.user_cost, c.quaternion_goal);
  auto t = make_transcription(c.transcription, *p.ocp);
  ASSERT_TRUE(t->has_hessian()) << "nx + nu = " << p.ocp->nx() + p.ocp->nu();
  std::mt19937 rng(1234);
  const int path_rows = 3;  // obstacle + SpeedLimit (2)
  for (int trial = 0; trial < 3; ++trial) {
    const std::vector<double> z = random_point(*t, p, rng, 0.03);
    // The obstacle constraint is not trivially inactive: at the last knot the
    // position is within a few barrier radii of the surface.
    const std::vector<double> g = constraint_values(*t, z);
    const double g_obstacle_terminal =
        g[static_cast<std::size_t>(path_row(c.transcription, *p.ocp, path_rows, c.horizon) + p.obstacle_row)];
    EXPECT_GT(g_obstacle_terminal, -3.0 * p.barrier_radius * p.barrier_radius) << "trial " << trial;
    const std::vector<double> lambda = random_multipliers(t->num_constraints(), rng);
    const double sigma = 0.5 + 0.25 * trial;
    const testing::NlpCheckResult r = testing::check_nlp(*t, z, lambda, sigma);
    EXPECT_TRUE(r.hessian_checked);
    EXPECT_TRUE(r.ok()) << "trial " << trial << "\n" << r.report();
  }
}

INSTANTIATE_TEST_SUITE_P(
    FreeFlyer, TranscriptionDerivatives,
    ::testing::Values(DerivativeCase{"multiple_shooting", "single", 4, CostSet::lqr_raw},
                      DerivativeCase{"multiple_shooting", "single", 4, CostSet::lqr_dtheta},
                      DerivativeCase{"multiple_shooting", "single", 4, CostSet::nmpc},
                      DerivativeCase{"multiple_shooting", "formation", 3, CostSet::lqr_raw},
                      DerivativeCase{"multiple_shooting", "formation", 3, CostSet::lqr_dtheta},
                      DerivativeCase{"multiple_shooting", "formation", 3, CostSet::nmpc},
                      DerivativeCase{"multiple_shooting", "single", 4, CostSet::lqr_dtheta, true, false},
                      DerivativeCase{"multiple_shooting", "single", 4, CostSet::lqr_raw, true, true},
                      DerivativeCase{"multiple_shooting", "formation", 3, CostSet::nmpc, true, true},
                      DerivativeCase{"collocation", "single", 4, CostSet::lqr_raw},
                      DerivativeCase{"collocation", "single", 4, CostSet::lqr_dtheta},
                      DerivativeCase{"collocation", "single", 4, CostSet::nmpc},
                      DerivativeCase{"collocation", "formation", 3, CostSet::lqr_raw},
                      DerivativeCase{"collocation", "formation", 3, CostSet::lqr_dtheta},
                      DerivativeCase{"collocation", "formation", 3, CostSet::nmpc},
                      DerivativeCase{"collocation", "single", 4, CostSet::lqr_dtheta, true, false},
                      DerivativeCase{"collocation", "single", 4, CostSet::lqr_raw, true, true},
                      DerivativeCase{"collocation", "formation", 3, CostSet::nmpc, true, true}),
    case_name);

// ---------------------------------------------------------------------------
// 2. Structure and bounds.

struct StructureCase {
  std::string transcription;
  std::string configuration;
  int horizon;
  bool quaternion_goal;
};

void PrintTo(const StructureCase& c, std::ostream* os) {
  *os << c.transcription << "/" << c.configuration << "/N=" << c.horizon << (c.quaternion_goal ? "/qgoal" : "");
}

class TranscriptionStructure : public ::testing::TestWithParam<StructureCase> {};

TEST_P(TranscriptionStructure, NnzCountsAndBoundsMatchTheLayout) {
  const StructureCase& c = GetParam();
  const Problem p = make_freeflyer_problem(c.configuration, c.horizon, CostSet::lqr_dtheta, false, c.quaternion_goal);
  const core::Ocp& ocp = *p.ocp;
  auto t = make_transcription(c.transcription, ocp);
  const bool colloc = c.transcription == "collocation";
  const int n = c.horizon, nx = ocp.nx(), nu = ocp.nu(), s = nx + nu;
  const int m = 3;  // path rows at stages 1..N (obstacle + SpeedLimit); none at stage 0
  const int goal_rows = c.quaternion_goal ? 3 : 0;  // Delta Theta(q_N, q_goal) = 0
  const auto tri = [](int d) { return d * (d + 1) / 2; };

  // Analytic counts (G = goal rows, dense over x_N).
  //   MS:          nz = N s + nx,    ng = N nx + N m + G,
  //                Jac = N (nx s + nx) + (N - 1) m s + m nx + G nx,   Hess = N tri(s) + tri(nx);
  //   collocation: nz = (2N + 1) s,  ng = 2 N nx + N m + G,
  //                Jac = N (2 nx)(3 s) + (N - 1) m s + m nx + G nx,   Hess = (2N + 1) tri(s).
  const int nz = colloc ? (2 * n + 1) * s : n * s + nx;
  const int ng = (colloc ? 2 * n * nx : n * nx) + n * m + goal_rows;
  const int jac_path = (n - 1) * m * s + m * nx + goal_rows * nx;
  const int jac_nnz = (colloc ? n * (2 * nx) * (3 * s) : n * (nx * s + nx)) + jac_path;
  const int hess_nnz = colloc ? (2 * n + 1) * tri(s) : n * tri(s) + tri(nx);
  EXPECT_EQ(t->num_variables(), nz);
  EXPECT_EQ(t->num_constraints(), ng);
  EXPECT_EQ(t->jacobian_structure().nnz(), jac_nnz);
  ASSERT_TRUE(t->has_hessian());
  EXPECT_EQ(t->hessian_structure().nnz(), hess_nnz);
  const std::vector<std::string> errors = testing::check_nlp_structures(*t);
  EXPECT_TRUE(errors.empty()) << errors.front();

  // Variable bounds.
  std::vector<double> zl(static_cast<std::size_t>(nz)), zu(zl.size()), gl(static_cast<std::size_t>(ng)), gu(gl.size());
  t->bounds(zl, zu, gl, gu);
  const int points = colloc ? 2 * n + 1 : n + 1;
  for (int j = 0; j < points; ++j) {
    const bool first = j == 0, last = j == points - 1;
    for (int i = 0; i < nx; ++i) {
      const auto at = static_cast<std::size_t>(j * s + i);
      double lo = ocp.state_lower()[i], hi = ocp.state_upper()[i];
      if (first) lo = hi = ocp.initial_state()[i];
      // The goal fixes p and v by bounds; a goal on q is imposed by the goal rows.
      if (last && i < 6) lo = hi = ocp.goal()[i];
      EXPECT_EQ(zl[at], lo) << "point " << j << " state " << i;
      EXPECT_EQ(zu[at], hi) << "point " << j << " state " << i;
    }
    if (last && !colloc) break;  // MS has no u_N
    for (int i = 0; i < nu; ++i) {
      const auto at = static_cast<std::size_t>(j * s + nx + i);
      EXPECT_EQ(zl[at], ocp.input_lower()[i]) << "point " << j << " input " << i;
      EXPECT_EQ(zu[at], ocp.input_upper()[i]) << "point " << j << " input " << i;
    }
  }
  // Constraint bounds: continuity rows 0 / 0, path rows -inf / 0, goal rows (last) 0 / 0.
  int row = 0;
  for (int k = 0; k <= n; ++k) {
    EXPECT_EQ(row, stage_row(c.transcription, ocp, m, k));
    const int d = k < n ? defect_rows(c.transcription, nx) : 0;
    for (int i = 0; i < d; ++i, ++row) {
      EXPECT_EQ(gl[static_cast<std::size_t>(row)], 0.0) << "continuity row " << row;
      EXPECT_EQ(gu[static_cast<std::size_t>(row)], 0.0) << "continuity row " << row;
    }
    for (int i = 0; i < (k == 0 ? 0 : m); ++i, ++row) {
      EXPECT_EQ(gl[static_cast<std::size_t>(row)], -kInf) << "path row " << row;
      EXPECT_EQ(gu[static_cast<std::size_t>(row)], 0.0) << "path row " << row;
    }
  }
  for (int i = 0; i < goal_rows; ++i, ++row) {
    EXPECT_EQ(gl[static_cast<std::size_t>(row)], 0.0) << "goal row " << row;
    EXPECT_EQ(gu[static_cast<std::size_t>(row)], 0.0) << "goal row " << row;
  }
  EXPECT_EQ(row, ng);
  if (c.quaternion_goal) {
    // The goal rows vanish at x_N = goal (whatever the sign of q) and not elsewhere.
    std::vector<double> z = t->pack(p.nominal);
    const auto last = static_cast<std::size_t>((colloc ? 2 * n : n) * s);
    std::vector<double> g = constraint_values(*t, z);
    for (int i = ng - goal_rows; i < ng; ++i) EXPECT_NEAR(g[static_cast<std::size_t>(i)], 0.0, 1e-15);
    for (int i = 6; i < 10; ++i) z[last + static_cast<std::size_t>(i)] *= -1.0;
    g = constraint_values(*t, z);
    for (int i = ng - goal_rows; i < ng; ++i) EXPECT_NEAR(g[static_cast<std::size_t>(i)], 0.0, 1e-15);
    const Eigen::Vector4d q_off = unit_quaternion(1.0, 0.2, 0.0, 0.0);
    for (int i = 0; i < 4; ++i) z[last + 6 + static_cast<std::size_t>(i)] = q_off[i];
    g = constraint_values(*t, z);
    double norm = 0.0;
    for (int i = ng - goal_rows; i < ng; ++i) norm += g[static_cast<std::size_t>(i)] * g[static_cast<std::size_t>(i)];
    EXPECT_GT(norm, 1e-4);
  }
}

INSTANTIATE_TEST_SUITE_P(FreeFlyer, TranscriptionStructure,
                         ::testing::Values(StructureCase{"multiple_shooting", "single", 4, false},
                                           StructureCase{"multiple_shooting", "formation", 3, false},
                                           StructureCase{"multiple_shooting", "single", 4, true},
                                           StructureCase{"collocation", "single", 4, false},
                                           StructureCase{"collocation", "formation", 3, false},
                                           StructureCase{"collocation", "formation", 3, true}),
                         [](const ::testing::TestParamInfo<StructureCase>& info) {
                           return info.param.transcription + "_" + info.param.configuration +
                                  (info.param.quaternion_goal ? "_qgoal" : "");
                         });

TEST(TranscriptionConstraints, PathRowsCarryTheObstacleAndUserConstraintValues) {
  // The path rows of stage k hold [obstacle; SpeedLimit] at (x_k, u_k), and at
  // the terminal stage at (x_N, 0).
  const Problem p = make_freeflyer_problem("single", 4, CostSet::nmpc);
  const core::Ocp& ocp = *p.ocp;
  std::mt19937 rng(7);
  for (const std::string& name : kFullSpace) {
    auto t = make_transcription(name, ocp);
    const std::vector<double> z = random_point(*t, p, rng, 0.05);
    const std::vector<double> g = constraint_values(*t, z);
    const core::Trajectory tr = t->trajectory(z);
    const SpeedLimit speed(kNx, ocp.nu());
    const int nu = ocp.nu(), s = kNx + nu;
    for (int k = 1; k <= ocp.horizon(); ++k) {
      // The input variables at knot k (collocation's trajectory() reports interval means).
      const int knot = (name == "collocation" ? 2 * k : k) * s;
      const Eigen::VectorXd u = k < ocp.horizon() ? Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(z.data() + knot + kNx, nu))
                                                  : Eigen::VectorXd::Zero(nu);
      Eigen::VectorXd expected(2);
      speed.evaluate(tr.x.col(k), u, ocp.stage_data(k), expected);
      const int row = path_row(name, ocp, 3, k);
      const Eigen::Vector3d d = tr.x.col(k).head<3>() - ocp.obstacles()[0].center;
      EXPECT_NEAR(g[static_cast<std::size_t>(row)], p.barrier_radius * p.barrier_radius - d.squaredNorm(), 1e-14)
          << name << " stage " << k;
      EXPECT_EQ(g[static_cast<std::size_t>(row + 1)], expected[0]) << name << " stage " << k;
      EXPECT_EQ(g[static_cast<std::size_t>(row + 2)], expected[1]) << name << " stage " << k;
    }
  }
}

// ---------------------------------------------------------------------------
// 3. pack / trajectory / initial guess.

TEST(TranscriptionPacking, MultipleShootingRoundTripsExactly) {
  const Problem p = make_freeflyer_problem("formation", 3, CostSet::lqr_raw);
  auto t = make_transcription("multiple_shooting", *p.ocp);
  const std::vector<double> z = t->pack(p.nominal);
  ASSERT_EQ(static_cast<int>(z.size()), t->num_variables());
  const core::Trajectory back = t->trajectory(z);
  EXPECT_EQ(back.x, p.nominal.x);
  EXPECT_EQ(back.u, p.nominal.u);
  ASSERT_EQ(back.t.size(), p.nominal.t.size());
  for (std::size_t k = 0; k < back.t.size(); ++k) EXPECT_EQ(back.t[k], p.ocp->time_at(static_cast<int>(k)));
  // And the other way: an arbitrary z survives trajectory -> pack.
  std::mt19937 rng(3);
  const std::vector<double> zr = random_point(*t, p, rng, 0.3);
  EXPECT_EQ(t->pack(t->trajectory(zr)), zr);
}

TEST(TranscriptionPacking, CollocationKeepsTheKnotsExactly) {
  const Problem p = make_freeflyer_problem("single", 4, CostSet::lqr_raw);
  auto t = make_transcription("collocation", *p.ocp);
  const int nx = p.ocp->nx(), nu = p.ocp->nu(), s = nx + nu, n = p.ocp->horizon();
  const std::vector<double> z = t->pack(p.nominal);
  ASSERT_EQ(static_cast<int>(z.size()), t->num_variables());
  auto x_at = [&](const std::vector<double>& v, int point) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data() + point * s, nx));
  };
  auto u_at = [&](const std::vector<double>& v, int point) {
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(v.data() + point * s + nx, nu));
  };
  // pack: knot k holds (x_k, u_k) exactly, the midpoint holds u_k, knot N holds u_{N-1}.
  for (int k = 0; k <= n; ++k) {
    EXPECT_EQ(x_at(z, 2 * k), p.nominal.x.col(k)) << "knot " << k;
    EXPECT_EQ(u_at(z, 2 * k), p.nominal.u.col(std::min(k, n - 1))) << "knot " << k;
    if (k < n) {
      EXPECT_EQ(u_at(z, 2 * k + 1), p.nominal.u.col(k)) << "midpoint " << k;
    }
  }
  // trajectory: the knots exactly, the input as the interval's Simpson mean.
  const core::Trajectory back = t->trajectory(z);
  EXPECT_EQ(back.x, p.nominal.x);
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd mean = (u_at(z, 2 * k) + 4.0 * u_at(z, 2 * k + 1) + u_at(z, 2 * k + 2)) / 6.0;
    EXPECT_LT((back.u.col(k) - mean).norm(), 1e-15) << "interval " << k;
  }
  ASSERT_EQ(back.t.size(), p.nominal.t.size());
  for (std::size_t k = 0; k < back.t.size(); ++k) EXPECT_EQ(back.t[k], p.ocp->time_at(static_cast<int>(k)));
  // An input constant over the horizon survives pack -> trajectory.
  core::Trajectory constant = p.nominal;
  constant.u = p.nominal.u.col(0).replicate(1, n);
  EXPECT_LT((t->trajectory(t->pack(constant)).u - constant.u).lpNorm<Eigen::Infinity>(), 1e-15);
  // The state knots of an arbitrary z survive trajectory -> pack (midpoints are refilled).
  std::mt19937 rng(4);
  const std::vector<double> zr = random_point(*t, p, rng, 0.3);
  const std::vector<double> again = t->pack(t->trajectory(zr));
  for (int k = 0; k <= n; ++k) EXPECT_EQ(x_at(again, 2 * k), x_at(zr, 2 * k)) << "knot " << k;
}

TEST(TranscriptionPacking, InitialGuessIsThePackedGuess) {
  const Problem p = make_freeflyer_problem("single", 4, CostSet::nmpc);
  for (const std::string& name : kFullSpace) {
    auto t = make_transcription(name, *p.ocp);
    std::vector<double> z(static_cast<std::size_t>(t->num_variables()), -7.0);
    // Default: the initial state held with zero inputs.
    core::Trajectory hold;
    hold.x = p.ocp->initial_state().replicate(1, p.ocp->horizon() + 1);
    hold.u = Eigen::MatrixXd::Zero(p.ocp->nu(), p.ocp->horizon());
    t->initial_guess(z);
    EXPECT_EQ(z, t->pack(hold)) << name;
    t->set_guess(p.nominal);
    t->initial_guess(z);
    EXPECT_EQ(z, t->pack(p.nominal)) << name;
    // A malformed guess is rejected naming the field.
    core::Trajectory bad = p.nominal;
    bad.x.conservativeResize(Eigen::NoChange, p.ocp->horizon());
    try {
      t->set_guess(bad);
      ADD_FAILURE() << name << ": a guess with N knots was accepted";
    } catch (const core::ValidationError& e) {
      EXPECT_EQ(e.field(), "guess") << name;
    }
  }
}

// ---------------------------------------------------------------------------
// 4. Constraint values on simulated trajectories.

/// An OCP without path constraints (every row is a dynamics defect).
std::unique_ptr<core::Ocp> dynamics_only(const std::shared_ptr<const FreeFlyerModel>& model, const std::vector<double>& params,
                                         int horizon, double dt) {
  auto ocp = std::make_unique<core::Ocp>(model, params, horizon, dt);
  ocp->set_initial_state(initial_state());
  return ocp;
}

TEST(TranscriptionDefects, MultipleShootingDefectsVanishOnAnRk4Trajectory) {
  for (const std::string config : {"single", "formation"}) {
    const auto a = problems::freeflyer::configuration_by_name(config);
    auto model = std::make_shared<const FreeFlyerModel>(FreeFlyerModel::for_assembly(a));
    auto ocp = dynamics_only(model, model->parameters(a), 4, 0.1);
    Eigen::MatrixXd u(ocp->nu(), 4);
    for (int k = 0; k < 4; ++k) {
      for (int i = 0; i < ocp->nu(); ++i) u(i, k) = 0.5 * std::cos(1.3 * i - 0.4 * k);
    }
    const core::Trajectory tr = simulate(*ocp, initial_state(), u);
    auto t = make_transcription("multiple_shooting", *ocp);
    const std::vector<double> g = constraint_values(*t, t->pack(tr));
    ASSERT_EQ(static_cast<int>(g.size()), 4 * kNx);
    double worst = 0.0;
    for (double v : g) worst = std::max(worst, std::abs(v));
    EXPECT_LT(worst, 1e-15) << config;
    // Sanity: a perturbed knot shows up in the defects of its interval.
    std::vector<double> z = t->pack(tr);
    z[static_cast<std::size_t>(2 * (kNx + ocp->nu()) + 1)] += 1e-3;  // p_y at knot 2
    const std::vector<double> g2 = constraint_values(*t, z);
    EXPECT_NEAR(g2[static_cast<std::size_t>(kNx + 1)], -1e-3, 1e-12) << config;
  }
}

/// Largest |defect| of the collocation rows on the RK4 trajectory of N steps over T.
double collocation_defect(int horizon, double total_time, const Eigen::VectorXd& input) {
  const auto a = problems::freeflyer::single_configuration();
  auto model = std::make_shared<const FreeFlyerModel>(FreeFlyerModel::for_assembly(a));
  auto ocp = dynamics_only(model, model->parameters(a), horizon, total_time / horizon);
  const core::Trajectory tr = simulate(*ocp, initial_state(), input.replicate(1, horizon));
  auto t = make_transcription("collocation", *ocp);
  const std::vector<double> g = constraint_values(*t, t->pack(tr));
  double worst = 0.0;
  for (double v : g) worst = std::max(worst, std::abs(v));
  return worst;
}

TEST(TranscriptionDefects, CollocationDefectsOfAnRk4TrajectoryShrinkFasterThanH3) {
  // Smooth (constant) rotor forces: thrust and torque, with an initial spin, so the
  // trajectory translates and tumbles.  Both RK4 and Hermite-Simpson have O(h^5)
  // local errors, so the defects shrink by ~2^4..2^5 per halving of dt (measured:
  // ~32).  The input must not vary between intervals: RK4 holds u_k over interval
  // k while the collocation rows of interval k use u_{k+1} at its end knot, and
  // pack() fills the midpoint with f(x_{k+1}, u_k), so a sampled smooth u(t_k)
  // leaves O(h^2) defects (ratio ~4 per halving) that are no discretization error.
  Eigen::VectorXd u(6);
  u << 0.4, -0.2, 0.3, 0.1, -0.5, 0.25;
  double previous = collocation_defect(4, 0.8, u);
  EXPECT_GT(previous, 1e-12);  // nontrivial at the coarsest grid
  EXPECT_LT(previous, 1e-4);
  for (int n : {8, 16, 32}) {
    const double d = collocation_defect(n, 0.8, u);
    EXPECT_GT(previous / d, 10.0) << "N = " << n << ": " << previous << " -> " << d;
    previous = d;
  }
}

// ---------------------------------------------------------------------------
// 5. Large models: no exact Hessian, Jacobian still exact.

/// A nonlinear chain of integrators: x = [pos (10), vel (10)], u (10),
///   pos_i' = vel_i,  vel_i' = u_i - 0.5 sin(pos_i) - 0.1 vel_i vel_{i+1 mod 10}.
class ChainModel : public core::ModelBase<ChainModel> {
 public:
  [[nodiscard]] std::string name() const override { return "chain"; }
  [[nodiscard]] int nx() const override { return 20; }
  [[nodiscard]] int nu() const override { return 10; }
  [[nodiscard]] int np() const override { return 0; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*p*/, std::span<T> xdot) const {
    using std::sin;
    using ad::sin;
    for (int i = 0; i < 10; ++i) {
      xdot[i] = x[10 + i];
      xdot[10 + i] = u[i] - 0.5 * sin(x[i]) - 0.1 * x[10 + i] * x[10 + (i + 1) % 10];
    }
  }
};

/// g = 0.01 |pos|^2 + u_0 vel_0 - 1 <= 0.
class ChainConstraint : public core::FunctionBase<ChainConstraint> {
 public:
  [[nodiscard]] int nx() const override { return 20; }
  [[nodiscard]] int nu() const override { return 10; }
  [[nodiscard]] int size() const override { return 1; }
  template <class T>
  void eval(std::span<const T> x, std::span<const T> u, std::span<const double> /*ref*/, std::span<T> g) const {
    T s = T(0.0);
    for (int i = 0; i < 10; ++i) s += x[i] * x[i];
    g[0] = 0.01 * s + u[0] * x[10] - 1.0;
  }
};

TEST(TranscriptionLargeModel, NoExactHessianAboveTheDualLimitButJacobianChecks) {
  auto model = std::make_shared<const ChainModel>();
  ASSERT_GT(model->nx() + model->nu(), core::VectorFunction::kMaxHessianInputs);
  core::Ocp ocp(model, {}, 3, 0.1);
  Eigen::VectorXd x0(20);
  for (int i = 0; i < 20; ++i) x0[i] = 0.1 * std::sin(i + 1.0);
  ocp.set_initial_state(x0);
  ocp.set_state_reference(Eigen::VectorXd::Constant(20, 0.5));
  auto stage = std::make_shared<core::TrackingResidual>(*model, std::vector<core::ResidualSegment>{{"x", 2.0}, {"u", 0.1}});
  ocp.add_stage_cost({"stage", stage, stage->weights()});
  auto terminal = std::make_shared<core::TrackingResidual>(*model, std::vector<core::ResidualSegment>{{"x", 5.0}});
  ocp.add_terminal_cost({"terminal", terminal, terminal->weights()});
  ocp.add_path_constraint({"chain", std::make_shared<ChainConstraint>(), core::StageRange{}});
  Eigen::MatrixXd u(10, 3);
  for (int k = 0; k < 3; ++k) {
    for (int i = 0; i < 10; ++i) u(i, k) = 0.3 * std::cos(0.5 * i + k);
  }
  const core::Trajectory nominal = simulate(ocp, x0, u);
  std::mt19937 rng(99);
  for (const std::string& name : core::transcription_table().names()) {
    auto t = make_transcription(name, ocp);
    EXPECT_FALSE(t->has_hessian()) << name;
    std::vector<double> z = t->pack(nominal);
    std::normal_distribution<double> noise(0.0, 0.1);
    for (double& v : z) v += noise(rng);
    const std::vector<double> lambda = random_multipliers(t->num_constraints(), rng);
    std::vector<double> h(static_cast<std::size_t>(t->hessian_structure().nnz()) + 1);
    EXPECT_FALSE(t->hessian(z, 1.0, lambda, h)) << name << ": hessian() must refuse";
    const testing::NlpCheckResult r = testing::check_nlp(*t, z, lambda, 1.0);
    EXPECT_FALSE(r.hessian_checked) << name;
    EXPECT_TRUE(r.ok()) << name << "\n" << r.report();
  }
}

// ---------------------------------------------------------------------------
// The checker itself: corrupted derivatives and structures are caught.

/// Forwards to a transcription, corrupting one thing.
class CorruptedNlp : public core::Nlp {
 public:
  enum class Fault { none, gradient, jacobian_value, jacobian_missing, jacobian_duplicate, jacobian_out_of_range,
                     hessian_value, hessian_upper, hessian_duplicate, hessian_missing };
  CorruptedNlp(Transcription& inner, Fault fault, int entry) : inner_(inner), fault_(fault), entry_(entry) {
    jac_ = inner.jacobian_structure();
    hess_ = inner.hessian_structure();
    const auto e = static_cast<std::size_t>(entry);
    switch (fault) {
      case Fault::jacobian_missing:
        jac_.rows.erase(jac_.rows.begin() + entry);
        jac_.cols.erase(jac_.cols.begin() + entry);
        break;
      case Fault::jacobian_duplicate:
        jac_.add(jac_.rows[e], jac_.cols[e]);
        break;
      case Fault::jacobian_out_of_range:
        jac_.add(inner.num_constraints(), 0);
        break;
      case Fault::hessian_upper:
        std::swap(hess_.rows[e], hess_.cols[e]);
        break;
      case Fault::hessian_duplicate:
        hess_.add(hess_.rows[e], hess_.cols[e]);
        break;
      case Fault::hessian_missing:
        hess_.rows.erase(hess_.rows.begin() + entry);
        hess_.cols.erase(hess_.cols.begin() + entry);
        break;
      default:
        break;
    }
  }
  int num_variables() const override { return inner_.num_variables(); }
  int num_constraints() const override { return inner_.num_constraints(); }
  void bounds(std::span<double> a, std::span<double> b, std::span<double> c, std::span<double> d) const override {
    inner_.bounds(a, b, c, d);
  }
  void initial_guess(std::span<double> z) const override { inner_.initial_guess(z); }
  bool objective(std::span<const double> z, double& f) override { return inner_.objective(z, f); }
  bool gradient(std::span<const double> z, std::span<double> g) override {
    const bool ok = inner_.gradient(z, g);
    if (fault_ == Fault::gradient) g[static_cast<std::size_t>(entry_)] += 1e-4;
    return ok;
  }
  bool constraints(std::span<const double> z, std::span<double> g) override { return inner_.constraints(z, g); }
  const core::SparsityPattern& jacobian_structure() const override { return jac_; }
  bool jacobian(std::span<const double> z, std::span<double> values) override {
    std::vector<double> v(static_cast<std::size_t>(inner_.jacobian_structure().nnz()));
    const bool ok = inner_.jacobian(z, v);
    if (fault_ == Fault::jacobian_value) v[static_cast<std::size_t>(entry_)] += 1e-4;
    if (fault_ == Fault::jacobian_missing) v.erase(v.begin() + entry_);
    v.resize(static_cast<std::size_t>(jac_.nnz()), 0.0);  // duplicates / extra entries carry 0
    std::copy(v.begin(), v.end(), values.begin());
    return ok;
  }
  bool has_hessian() const override { return inner_.has_hessian(); }
  const core::SparsityPattern& hessian_structure() const override { return hess_; }
  bool hessian(std::span<const double> z, double sigma, std::span<const double> lambda,
               std::span<double> values) override {
    std::vector<double> v(static_cast<std::size_t>(inner_.hessian_structure().nnz()));
    const bool ok = inner_.hessian(z, sigma, lambda, v);
    if (fault_ == Fault::hessian_value) v[static_cast<std::size_t>(entry_)] += 1e-4;
    if (fault_ == Fault::hessian_missing) v.erase(v.begin() + entry_);
    v.resize(static_cast<std::size_t>(hess_.nnz()), 0.0);
    std::copy(v.begin(), v.end(), values.begin());
    return ok;
  }

 private:
  Transcription& inner_;
  Fault fault_;
  int entry_;
  core::SparsityPattern jac_, hess_;
};

/// The first structure entry whose value at z is clearly nonzero (so that
/// dropping it changes the matrix).
int nonzero_entry(std::span<const double> values, std::size_t from) {
  for (std::size_t i = from; i < values.size(); ++i) {
    if (std::abs(values[i]) > 1e-2) return static_cast<int>(i);
  }
  return -1;
}

TEST(NlpCheck, CatchesCorruptedDerivativesAndStructures) {
  using Fault = CorruptedNlp::Fault;
  const Problem p = make_freeflyer_problem("single", 4, CostSet::lqr_dtheta);
  std::mt19937 rng(5);
  for (const std::string& name : kFullSpace) {
    auto t = make_transcription(name, *p.ocp);
    const std::vector<double> z = random_point(*t, p, rng, 0.03);
    const std::vector<double> lambda = random_multipliers(t->num_constraints(), rng);
    std::vector<double> jv(static_cast<std::size_t>(t->jacobian_structure().nnz()));
    std::vector<double> hv(static_cast<std::size_t>(t->hessian_structure().nnz()));
    ASSERT_TRUE(t->jacobian(z, jv));
    ASSERT_TRUE(t->hessian(z, 1.0, lambda, hv));
    // An off-diagonal Hessian entry with a clearly nonzero value.
    int off_diagonal = -1;
    for (std::size_t i = 0; i < hv.size() && off_diagonal < 0; ++i) {
      const core::SparsityPattern& hs = t->hessian_structure();
      if (hs.rows[i] != hs.cols[i] && std::abs(hv[i]) > 1e-2) off_diagonal = static_cast<int>(i);
    }
    ASSERT_GE(off_diagonal, 0);
    const int jac_entry = nonzero_entry(jv, jv.size() / 2);
    const int hess_entry = nonzero_entry(hv, hv.size() / 2);
    ASSERT_GE(jac_entry, 0);
    ASSERT_GE(hess_entry, 0);

    const testing::NlpCheckResult clean = testing::check_nlp(*t, z, lambda, 1.0);
    EXPECT_TRUE(clean.ok()) << name << "\n" << clean.report();

    struct Expect {
      Fault fault;
      int entry;
      bool structure_error;
      std::string what;
    };
    const std::vector<Expect> cases = {
        {Fault::gradient, 0, false, "gradient"},
        {Fault::jacobian_value, jac_entry, false, "jacobian value"},
        {Fault::jacobian_missing, jac_entry, false, "jacobian entry missing"},
        {Fault::jacobian_duplicate, 0, true, "jacobian duplicate"},
        {Fault::jacobian_out_of_range, 0, true, "jacobian out of range"},
        {Fault::hessian_value, hess_entry, false, "hessian value"},
        {Fault::hessian_upper, off_diagonal, true, "hessian upper"},
        {Fault::hessian_duplicate, 0, true, "hessian duplicate"},
        {Fault::hessian_missing, hess_entry, false, "hessian entry missing"},
    };
    for (const Expect& e : cases) {
      CorruptedNlp bad(*t, e.fault, e.entry);
      const testing::NlpCheckResult r = testing::check_nlp(bad, z, lambda, 1.0);
      EXPECT_FALSE(r.ok()) << name << ": " << e.what << " not caught\n" << r.report();
      EXPECT_EQ(!r.structure_errors.empty(), e.structure_error) << name << ": " << e.what << "\n" << r.report();
    }
    // The corrupted gradient entry is located.
    CorruptedNlp bad_gradient(*t, Fault::gradient, 0);
    const testing::NlpCheckResult rg = testing::check_nlp(bad_gradient, z, lambda, 1.0);
    EXPECT_EQ(rg.gradient.row, 0) << rg.report();
    // A corrupted Jacobian value is reported at its (row, col).
    CorruptedNlp bad_jacobian(*t, Fault::jacobian_value, jac_entry);
    const testing::NlpCheckResult rj = testing::check_nlp(bad_jacobian, z, lambda, 1.0);
    EXPECT_EQ(rj.jacobian.row, t->jacobian_structure().rows[static_cast<std::size_t>(jac_entry)]);
    EXPECT_EQ(rj.jacobian.col, t->jacobian_structure().cols[static_cast<std::size_t>(jac_entry)]);
  }
}


// ---------------------------------------------------------------------------
// Single shooting: the condensed NLP over the inputs.

TEST(SingleShooting, DerivativesMatchFiniteDifferences) {
  // Adjoint gradient and forward-sensitivity Jacobian (bound rows, obstacle and
  // SpeedLimit rows, the goal: equality rows on p, v and, with a quaternion
  // goal, the Delta Theta rows) against central differences.
  for (const bool quaternion_goal : {false, true}) {
    const Problem p = make_freeflyer_problem("single", 5, CostSet::nmpc, true, quaternion_goal);
    auto t = make_transcription("single_shooting", *p.ocp);
    EXPECT_EQ(t->name(), "single_shooting");
    EXPECT_FALSE(t->has_hessian());
    ASSERT_EQ(t->num_variables(), 5 * p.ocp->nu());
    EXPECT_TRUE(testing::check_nlp_structures(*t).empty());
    std::mt19937 rng(11);
    std::vector<double> z = t->pack(p.nominal);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (double& v : z) v += noise(rng);
    const std::vector<double> lambda = random_multipliers(t->num_constraints(), rng);
    const testing::NlpCheckResult r = testing::check_nlp(*t, z, lambda, 1.0);
    EXPECT_TRUE(r.ok()) << "quaternion goal " << quaternion_goal << "\n" << r.report();
  }
}

TEST(SingleShooting, AgreesWithMultipleShootingOnAConsistentTrajectory) {
  // At inputs u the single-shooting states are the RK4 rollout: the objective
  // equals multiple shooting's at that trajectory, the bound rows are the
  // states, the path rows equal multiple shooting's path rows.
  const Problem p = make_freeflyer_problem("single", 4, CostSet::nmpc, true, true);
  const core::Ocp& ocp = *p.ocp;
  auto ss = make_transcription("single_shooting", ocp);
  auto ms = make_transcription("multiple_shooting", ocp);
  const std::vector<double> zs = ss->pack(p.nominal);
  const core::Trajectory rolled = ss->trajectory(zs);
  EXPECT_LT((rolled.x - p.nominal.x).cwiseAbs().maxCoeff(), 1e-14);
  const std::vector<double> zm = ms->pack(rolled);
  double fs = 0.0, fm = 0.0;
  ASSERT_TRUE(ss->objective(zs, fs));
  ASSERT_TRUE(ms->objective(zm, fm));
  EXPECT_NEAR(fs, fm, 1e-12 * std::abs(fm));
  const std::vector<double> gs = constraint_values(*ss, zs);
  const std::vector<double> gm = constraint_values(*ms, zm);
  std::vector<double> ls(gs.size()), us(gs.size()), zl(zs.size()), zu(zs.size());
  ss->bounds(zl, zu, ls, us);
  // Stage by stage: 13 bounded states (every state component has finite bounds
  // in this problem), then 3 path rows; stage 0 has neither.  Multiple shooting:
  // 13 defect rows per stage k < N, then the path rows.
  const int nx = ocp.nx(), n = ocp.horizon(), m = 3;
  int row_ss = 0;
  for (int k = 1; k <= n; ++k) {
    for (int i = 0; i < nx; ++i, ++row_ss) {
      EXPECT_EQ(gs[static_cast<std::size_t>(row_ss)], rolled.x(i, k)) << "stage " << k << " state " << i;
      if (k == n && i < 6) {
        EXPECT_EQ(ls[static_cast<std::size_t>(row_ss)], ocp.goal()[i]) << "the goal is an equality row";
        EXPECT_EQ(us[static_cast<std::size_t>(row_ss)], ocp.goal()[i]);
      } else {
        EXPECT_EQ(ls[static_cast<std::size_t>(row_ss)], ocp.state_lower()[i]);
        EXPECT_EQ(us[static_cast<std::size_t>(row_ss)], ocp.state_upper()[i]);
      }
    }
    const int row_ms = (k < n ? (k + 1) * nx : n * nx) + (k - 1) * m;
    for (int j = 0; j < m; ++j, ++row_ss)
      EXPECT_NEAR(gs[static_cast<std::size_t>(row_ss)], gm[static_cast<std::size_t>(row_ms + j)], 1e-13) << "stage " << k;
  }
  // The quaternion goal's Delta Theta rows come last in both.
  for (int j = 1; j <= 3; ++j)
    EXPECT_NEAR(gs[gs.size() - static_cast<std::size_t>(j)], gm[gm.size() - static_cast<std::size_t>(j)], 1e-13);
  EXPECT_EQ(static_cast<std::size_t>(row_ss + 3), gs.size());
}

TEST(SingleShooting, NonFiniteInputsAndDivergingRolloutsAreRefused) {
  const Problem p = make_freeflyer_problem("single", 4, CostSet::nmpc);
  auto t = make_transcription("single_shooting", *p.ocp);
  std::vector<double> z = t->pack(p.nominal);
  std::vector<double> g(static_cast<std::size_t>(t->num_constraints()));
  std::vector<double> grad(z.size());
  double f = 0.0;
  z[3] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(t->objective(z, f));
  EXPECT_FALSE(t->gradient(z, grad));
  EXPECT_FALSE(t->constraints(z, g));
  EXPECT_FALSE(t->trajectory(z).x.allFinite());
  z[3] = 1e200;  // finite, but the rollout overflows
  EXPECT_FALSE(t->objective(z, f));
  // A malformed guess names the field.
  core::Trajectory bad = p.nominal;
  bad.u.conservativeResize(Eigen::NoChange, 2);
  EXPECT_THROW(t->set_guess(bad), core::ValidationError);
}

}  // namespace
}  // namespace ocplab::backends::transcription
