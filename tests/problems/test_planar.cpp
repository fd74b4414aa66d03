// The "planar" model family (problems/models/planar.cpp), used only through the
// registry: it is reachable by name, builds from YAML, its dynamics match hand
// computations and closed forms, its AD Jacobians match finite differences, and
// bad `model:` sections are rejected with file:line and the field.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "core/derivative_check.hpp"
#include "core/validation.hpp"
#include "integrators/rk4.hpp"
#include "problems/io/yaml_reader.hpp"
#include "problems/model_family.hpp"

namespace ocplab::problems {
namespace {

constexpr const char* kFile = "planar.yaml";

/// Builds the `model:` section of `yaml` the way a scenario loader does: the
/// `family` key is read first, the family reads the rest.
ModelSetup build(const std::string& yaml) {
  const io::YamlReader root = io::YamlReader::from_string(yaml, kFile);
  const io::YamlReader section = root["model"];
  return model_family(section["family"].as_string()).build(section);
}

/// The message of the ValidationError thrown by build(yaml) ("" if none).
std::string error_of(const std::string& yaml) {
  try {
    (void)build(yaml);
  } catch (const core::ValidationError& e) {
    return e.what();
  }
  return "";
}

const std::string kCustom =
    "model:\n"                                                 // 1
    "  family: planar\n"                                       // 2
    "  mass: 4.0\n"                                            // 3
    "  inertia: 0.1\n"                                         // 4
    "  friction: 2.0\n"                                        // 5
    "  clearance_radius: 0.5\n"                                // 6
    "  thrusters:\n"                                           // 7
    "    - {position: [0.2, 0.0], direction: [0, 1]}\n"        // 8
    "    - {position: [-0.2, 0.0], direction: [0, 1]}\n"       // 9
    "    - {position: [0.0, 0.1], direction: [0.6, -0.8]}\n";  // 10

TEST(PlanarFamily, IsFoundThroughTheRegistry) {
  const ModelFamily& f = model_family("planar");
  EXPECT_EQ(f.name(), "planar");
  EXPECT_FALSE(f.description().empty());
  const std::vector<std::string> names = model_family_names();
  EXPECT_NE(std::find(names.begin(), names.end(), "planar"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "freeflyer"), names.end());
}

TEST(PlanarFamily, BuildsTheDefaultLayout) {
  const ModelSetup s = build("model: {family: planar}\n");
  const core::Model& m = *s.model;
  EXPECT_EQ(m.name(), "planar");
  EXPECT_EQ(m.nx(), 6);
  EXPECT_EQ(m.nu(), 8);
  EXPECT_EQ(m.np(), 3 + 4 * 8);
  EXPECT_EQ(m.ndx(), 6);
  EXPECT_DOUBLE_EQ(s.clearance_radius, 0.3);
  ASSERT_EQ(s.parameters.size(), 35u);
  EXPECT_EQ(s.parameters[0], 10.0);
  EXPECT_EQ(s.parameters[1], 0.25);
  EXPECT_EQ(s.parameters[2], 0.0);
  // Thruster 1: corner (+a, +a), force along -x.
  EXPECT_EQ(s.parameters[3], -1.0);
  EXPECT_EQ(s.parameters[4], 0.0);
  EXPECT_EQ(s.parameters[5], 0.2);
  EXPECT_EQ(s.parameters[6], 0.2);
  EXPECT_NO_THROW(m.validate_parameters(s.parameters));

  const std::vector<core::StateGroup> g = m.state_groups();
  ASSERT_EQ(g.size(), 4u);
  EXPECT_EQ(m.group("p").offset, 0);
  EXPECT_EQ(m.group("p").size, 2);
  EXPECT_EQ(m.group("p").kind, core::GroupKind::vector);
  EXPECT_EQ(m.group("yaw").offset, 2);
  EXPECT_EQ(m.group("yaw").size, 1);
  EXPECT_EQ(m.group("yaw").kind, core::GroupKind::angle);
  EXPECT_EQ(m.group("v").offset, 3);
  EXPECT_EQ(m.group("v").size, 2);
  EXPECT_EQ(m.group("yaw_rate").offset, 5);
  EXPECT_EQ(m.group("yaw_rate").size, 1);
  EXPECT_TRUE(m.quaternion_offsets().empty());
  EXPECT_EQ(m.state_names(), (std::vector<std::string>{"px", "py", "yaw", "vx", "vy", "yaw_rate"}));
  EXPECT_EQ(m.input_names().front(), "f1");
  EXPECT_EQ(m.input_names().back(), "f8");
}

TEST(PlanarFamily, BuildsCustomThrustersIntoTheParameterLayout) {
  const ModelSetup s = build(kCustom);
  EXPECT_EQ(s.model->nu(), 3);
  EXPECT_DOUBLE_EQ(s.clearance_radius, 0.5);
  const std::vector<double> expected{4.0, 0.1, 2.0, 0, 1, 0.2, 0, 0, 1, -0.2, 0, 0.6, -0.8, 0.0, 0.1};
  EXPECT_EQ(s.parameters, expected);
}

TEST(PlanarModel, PureCoupleSpinsUpTheYawRateOnly) {
  const ModelSetup s = build("model: {family: planar}\n");
  // Thrusters 1 (corner (+,+), force -x) and 5 (corner (-,-), force +x): a couple of 2 f a.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(8);
  const double f = 0.7;
  u[0] = f;
  u[4] = f;
  Eigen::VectorXd x(6);
  x << 0.3, -1.2, 0.9, 0.0, 0.0, 0.0;
  Eigen::VectorXd xdot(6);
  s.model->evaluate(x, u, s.parameters, xdot);
  EXPECT_NEAR(xdot[3], 0.0, 1e-15);
  EXPECT_NEAR(xdot[4], 0.0, 1e-15);
  EXPECT_NEAR(xdot[5], 2.0 * f * 0.2 / 0.25, 1e-14);
  EXPECT_EQ(xdot[0], 0.0);
  EXPECT_EQ(xdot[2], 0.0);
}

TEST(PlanarModel, BodyXForceAtNinetyDegreesAcceleratesPlusY) {
  const ModelSetup s = build("model: {family: planar}\n");
  // Thrusters 3 (corner (-,+)) and 5 (corner (-,-)) both push along body +x, torques cancel.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(8);
  u[2] = 1.5;
  u[4] = 1.5;
  Eigen::VectorXd x(6);
  x << 1.0, 2.0, std::numbers::pi / 2, 0.4, -0.3, 0.2;
  Eigen::VectorXd xdot(6);
  s.model->evaluate(x, u, s.parameters, xdot);
  EXPECT_EQ(xdot[0], 0.4);
  EXPECT_EQ(xdot[1], -0.3);
  EXPECT_EQ(xdot[2], 0.2);
  EXPECT_NEAR(xdot[3], 0.0, 1e-15);
  EXPECT_NEAR(xdot[4], 3.0 / 10.0, 1e-15);
  EXPECT_NEAR(xdot[5], 0.0, 1e-15);
}

TEST(PlanarModel, FrictionOpposesTheVelocity) {
  const ModelSetup s = build(kCustom);  // m = 4, c = 2
  Eigen::VectorXd x(6);
  x << 0.0, 0.0, 0.3, 1.0, -0.5, 0.0;
  Eigen::VectorXd xdot(6);
  s.model->evaluate(x, Eigen::VectorXd::Zero(3), s.parameters, xdot);
  EXPECT_NEAR(xdot[3], -2.0 * 1.0 / 4.0, 1e-15);
  EXPECT_NEAR(xdot[4], -2.0 * -0.5 / 4.0, 1e-15);
}

TEST(PlanarModel, AdJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(61);
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (const std::string& yaml : {std::string("model: {family: planar}\n"), kCustom}) {
    const ModelSetup s = build(yaml);
    for (int k = 0; k < 20; ++k) {
      Eigen::VectorXd x(6);
      x << n(rng), n(rng), angle(rng), n(rng), n(rng), n(rng);
      const Eigen::VectorXd u = Eigen::VectorXd::Random(s.model->nu());
      const auto r = core::check_model_jacobian(*s.model, x, u, s.parameters);
      EXPECT_TRUE(r.ok) << r.report();
    }
  }
}

// The exact Hessians of the NLP backends come from the same eval through nested
// duals; yaw enters through sin/cos, so the second derivatives are not trivial.
TEST(PlanarModel, WeightedHessianMatchesFiniteDifferencesOfTheJacobian) {
  std::mt19937 rng(62);
  std::normal_distribution<double> n;
  for (const std::string& yaml : {std::string("model: {family: planar}\n"), kCustom}) {
    const ModelSetup s = build(yaml);
    const core::Model& m = *s.model;
    const int nu = m.nu();
    const int nz = 6 + nu;
    Eigen::VectorXd x(6);
    x << n(rng), n(rng), 2.0 * n(rng), n(rng), n(rng), n(rng);
    const Eigen::VectorXd u = Eigen::VectorXd::Random(nu);
    Eigen::VectorXd lambda(6);
    for (int i = 0; i < 6; ++i) lambda[i] = n(rng);
    Eigen::VectorXd f(6);
    Eigen::MatrixXd jx(6, 6), ju(6, nu), h(nz, nz);
    m.hessian(x, u, s.parameters, lambda, f, jx, ju, h);
    double largest = 0.0;
    const double step = 1e-6;
    for (int j = 0; j < nz; ++j) {
      Eigen::VectorXd xp = x, xm = x, up = u, um = u;
      if (j < 6) {
        xp[j] += step;
        xm[j] -= step;
      } else {
        up[j - 6] += step;
        um[j - 6] -= step;
      }
      Eigen::VectorXd fp(6), fm(6);
      Eigen::MatrixXd jxp(6, 6), jup(6, nu), jxm(6, 6), jum(6, nu);
      m.jacobian(xp, up, s.parameters, fp, jxp, jup);
      m.jacobian(xm, um, s.parameters, fm, jxm, jum);
      Eigen::MatrixXd jp(6, nz), jm(6, nz);
      jp << jxp, jup;
      jm << jxm, jum;
      const Eigen::VectorXd col = (jp - jm).transpose() * lambda / (2 * step);
      EXPECT_LT((col - h.col(j)).cwiseAbs().maxCoeff(), 1e-6) << j;
      largest = std::max(largest, h.col(j).cwiseAbs().maxCoeff());
    }
    EXPECT_GT(largest, 1e-3);  // the yaw-yaw and yaw-u blocks are not zero
    EXPECT_LT((h - h.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(PlanarModel, Rk4IntegratesAConstantBodyForceToTheClosedForm) {
  const ModelSetup s = build("model: {family: planar, mass: 5.0}\n");
  // Thrusters 3 + 5 push along body +x (2 u3), 2 + 4 along body -y (2 u2), torques cancel:
  // at zero yaw rate the yaw stays put and the acceleration is constant.
  Eigen::VectorXd u = Eigen::VectorXd::Zero(8);
  u[2] = u[4] = 0.8;
  u[1] = u[3] = 0.3;
  const double yaw = 0.7;
  const Eigen::Vector2d force_body(1.6, -0.6);
  const Eigen::Vector2d a = Eigen::Rotation2Dd(yaw) * force_body / 5.0;
  const Eigen::Vector2d p0(0.5, -1.0);
  const Eigen::Vector2d v0(0.2, 0.1);
  Eigen::VectorXd x(6);
  x << p0.x(), p0.y(), yaw, v0.x(), v0.y(), 0.0;  // (scalars: a fixed 2-vector in the comma initializer trips GCC 12's -Warray-bounds under AVX)
  integrators::Rk4 rk4(*s.model);
  const double h = 0.1;
  Eigen::VectorXd next(6);
  for (int k = 0; k < 30; ++k) {
    rk4.step(x, u, s.parameters, h, next);
    x = next;
  }
  const double t = 30 * h;
  const Eigen::Vector2d p = p0 + v0 * t + 0.5 * a * t * t;
  const Eigen::Vector2d v = v0 + a * t;
  EXPECT_LT((x.head<2>() - p).norm(), 1e-10);
  EXPECT_LT((x.segment<2>(3) - v).norm(), 1e-10);
  EXPECT_NEAR(x[2], yaw, 1e-12);
  EXPECT_NEAR(x[5], 0.0, 1e-12);
  EXPECT_GT((p - p0).norm(), 1.0);  // the motion is not trivially small
}

TEST(PlanarFamily, InputUnitsAreNewtonsOnly) {
  const io::YamlReader root = io::YamlReader::from_string("model: {family: planar}\nu: 3\n", kFile);
  const ModelFamily& f = model_family("planar");
  EXPECT_EQ(f.input_from_unit(1.5, "", root["u"]), 1.5);
  EXPECT_EQ(f.input_from_unit(1.5, "N", root["u"]), 1.5);
  try {
    (void)f.input_from_unit(1.5, "rpm", root["u"]);
    FAIL() << "rpm accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("planar.yaml:2: u: unknown input unit 'rpm'"), std::string::npos)
        << e.what();
  }
}

struct BadCase {
  std::string yaml;
  std::string expected;  // substring of the message: "<file>:<line>: <field>: <reason>"
};

TEST(PlanarFamily, RejectsBadSectionsWithFileLineAndField) {
  const std::vector<BadCase> cases = {
      {"model:\n  family: planar\n  mas: 10.0\n", "planar.yaml:3: model.mas: unknown key"},
      {"model:\n  family: planar\n  mass: 0\n", "planar.yaml:3: model.mass: must be positive (got 0)"},
      {"model:\n  family: planar\n  mass: -2.5\n", "planar.yaml:3: model.mass: must be positive (got -2.5)"},
      {"model:\n  family: planar\n  mass: .inf\n", "planar.yaml:3: model.mass: must be finite"},
      {"model:\n  family: planar\n  inertia: 0\n", "planar.yaml:3: model.inertia: must be positive"},
      {"model:\n  family: planar\n  friction: -0.1\n", "planar.yaml:3: model.friction: must be non-negative"},
      {"model:\n  family: planar\n  clearance_radius: 0.1\n",
       "planar.yaml:3: model.clearance_radius: clearance radius 0.1 m does not enclose thruster 0"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [0.5, 0], direction: [1, 0]}\n"
       "    - {position: [0, 0.5], direction: [1, 0]}\n    - {position: [0, 0], direction: [0, 1]}\n",
       "planar.yaml:2: model: clearance radius 0.3 m does not enclose thruster 0"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [0.2, 0], direction: [0, 1]}\n"
       "    - {position: [-0.2, 0], direction: [0, 1.1]}\n",
       "planar.yaml:5: model.thrusters[1].direction: must be a unit vector (norm 1.1"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [0.2, 0], direction: [0, 1]}\n"
       "    - {position: [-0.2, 0], direction: [0, 1]}\n    - {position: [0.1, 0], direction: [0, -1]}\n",
       "planar.yaml:4: model.thrusters: the thrusters span a wrench space of rank 2 < 3"},
      {"model:\n  family: planar\n  thrusters: []\n", "planar.yaml:3: model.thrusters: the thrusters span a wrench "
                                                      "space of rank 0 < 3"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [0.2, 0], dir: [0, 1]}\n",
       "planar.yaml:4: model.thrusters[0]: missing required key 'direction'"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [0.2, 0], direction: [0, 1], force: 2}\n",
       "planar.yaml:4: model.thrusters[0].force: unknown key"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [0.2, 0, 0], direction: [0, 1]}\n",
       "planar.yaml:4: model.thrusters[0].position: must have 2 entries (got 3)"},
      {"model:\n  family: planar\n  thrusters:\n    - {position: [.inf, 0], direction: [0, 1]}\n",
       "planar.yaml:4: model.thrusters[0].position: must be finite"},
      {"model:\n  family: planar\n  thrusters:\n    - [0.2, 0]\n", "planar.yaml:4: model.thrusters[0]: must be a map"},
      {"model:\n  family: planar\n  thrusters: 8\n", "planar.yaml:3: model.thrusters: must be a list"},
  };
  for (const BadCase& c : cases) {
    const std::string message = error_of(c.yaml);
    EXPECT_NE(message.find(c.expected), std::string::npos)
        << "yaml:\n" << c.yaml << "expected: " << c.expected << "\ngot: " << (message.empty() ? "(no error)" : message);
  }
}

TEST(PlanarModel, ValidateParametersNamesTheBadEntry) {
  const ModelSetup s = build(kCustom);
  const core::Model& m = *s.model;
  const auto field_of = [&](std::vector<double> p) {
    try {
      m.validate_parameters(p);
    } catch (const core::ValidationError& e) {
      return e.field();
    }
    return std::string("(accepted)");
  };
  std::vector<double> p = s.parameters;
  p[0] = -1.0;
  EXPECT_EQ(field_of(p), "parameters.mass");
  p = s.parameters;
  p[1] = 0.0;
  EXPECT_EQ(field_of(p), "parameters.inertia");
  p = s.parameters;
  p[2] = -0.5;
  EXPECT_EQ(field_of(p), "parameters.friction");
  p = s.parameters;
  p[3 + 4 * 2] = 0.7;  // thruster 3's d_x: |d| != 1
  EXPECT_EQ(field_of(p), "parameters.thrusters[2].direction");
  p = s.parameters;
  p[3 + 4 * 2] = 0.0;  // thruster 3 along y at x = 0: three parallel thrusters, rank 2
  p[3 + 4 * 2 + 1] = 1.0;
  p[3 + 4 * 2 + 3] = 0.0;
  EXPECT_EQ(field_of(p), "parameters.thrusters");
  p = s.parameters;
  p.pop_back();
  EXPECT_EQ(field_of(p), "parameters");
  EXPECT_EQ(field_of(s.parameters), "(accepted)");
}

}  // namespace
}  // namespace ocplab::problems
