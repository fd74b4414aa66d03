#include "problems/freeflyer/freeflyer_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "core/derivative_check.hpp"
#include "core/manifold.hpp"
#include "core/validation.hpp"
#include "integrators/rk4.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "tests/support/allocation_counter.hpp"

namespace ocplab::problems::freeflyer {
namespace {

Eigen::VectorXd random_state(std::mt19937& rng) {
  std::normal_distribution<double> n;
  Eigen::VectorXd x(13);
  for (int i = 0; i < 13; ++i) x[i] = n(rng);
  x.segment<4>(6).normalize();
  return x;
}

TEST(FreeFlyerModel, MatchesNewtonEulerWrittenWithEigen) {
  std::mt19937 rng(21);
  for (const std::string& name : configuration_names()) {
    const RigidAssembly a = configuration_by_name(name);
    const FreeFlyerModel model = FreeFlyerModel::for_assembly(a);
    const std::vector<double> p = model.parameters(a);
    const Eigen::VectorXd x = random_state(rng);
    const Eigen::VectorXd u = Eigen::VectorXd::Random(model.nu());
    Eigen::VectorXd xdot(13);
    model.evaluate(x, u, p, xdot);
    const Eigen::VectorXd wrench = a.actuation * u;
    const Eigen::Quaterniond q(x[6], x[7], x[8], x[9]);
    const Eigen::Vector3d w = x.segment<3>(10);
    EXPECT_LT((xdot.head<3>() - x.segment<3>(3)).norm(), 1e-15);
    EXPECT_LT((xdot.segment<3>(3) - q.toRotationMatrix() * wrench.head<3>() / a.mass).norm(), 1e-14);
    const Eigen::Vector3d wdot = a.inertia.inverse() * (wrench.tail<3>() - w.cross(a.inertia * w));
    EXPECT_LT((xdot.segment<3>(10) - wdot).norm(), 1e-12 * std::max(1.0, wdot.norm()));
    const Eigen::Quaterniond qd = q * Eigen::Quaterniond(0, w.x(), w.y(), w.z());
    EXPECT_LT((xdot.segment<4>(6) - 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z())).norm(), 1e-15);
  }
}

TEST(FreeFlyerModel, AdJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(22);
  for (const std::string& name : configuration_names()) {
    const RigidAssembly a = configuration_by_name(name);
    const FreeFlyerModel model = FreeFlyerModel::for_assembly(a);
    const std::vector<double> p = model.parameters(a);
    for (int k = 0; k < 10; ++k) {
      const auto r = core::check_model_jacobian(model, random_state(rng), Eigen::VectorXd::Random(model.nu()), p);
      EXPECT_TRUE(r.ok) << name << ": " << r.report();
    }
  }
}

TEST(FreeFlyerModel, Rk4SensitivitiesMatchFiniteDifferencesForSingleAndFormation) {
  std::mt19937 rng(23);
  for (const std::string name : {"single", "formation"}) {
    const RigidAssembly a = configuration_by_name(name);
    const FreeFlyerModel model = FreeFlyerModel::for_assembly(a);
    const std::vector<double> p = model.parameters(a);
    integrators::Rk4 rk4(model, {.substeps = 2});
    const int nu = model.nu();
    const Eigen::VectorXd x = random_state(rng);
    const Eigen::VectorXd u = 0.5 * Eigen::VectorXd::Random(nu);
    Eigen::VectorXd xn(13);
    Eigen::MatrixXd fa(13, 13), fb(13, nu);
    rk4.step_with_sensitivities(x, u, p, 0.1, xn, fa, fb);
    Eigen::VectorXd z(13 + nu);
    z << x, u;
    Eigen::MatrixXd jz(13, 12 + nu);
    jz << fa * core::tangent_basis(x, model.quaternion_offsets()), fb;
    auto f = [&](const Eigen::VectorXd& zz) {
      Eigen::VectorXd out(13);
      rk4.step(zz.head(13), zz.tail(nu), p, 0.1, out);
      return out;
    };
    const auto r = core::check_jacobian(f, z, jz, model.quaternion_offsets());
    EXPECT_TRUE(r.ok) << name << ": " << r.report();
  }
}

TEST(FreeFlyerModel, ConfigurationSwitchChangesParametersOnly) {
  const FreeFlyerModel model(6);
  const std::vector<double> single = model.parameters(single_configuration());
  const std::vector<double> payload = model.parameters(payload_configuration());
  EXPECT_EQ(single.size(), payload.size());
  // Same thrust command accelerates the heavier assembly less.
  Eigen::VectorXd x = Eigen::VectorXd::Zero(13);
  x[6] = 1.0;
  const Eigen::VectorXd u = Eigen::VectorXd::Constant(6, 0.5);
  Eigen::VectorXd f1(13), f2(13);
  model.evaluate(x, u, single, f1);
  model.evaluate(x, u, payload, f2);
  EXPECT_NEAR(f1[5] / f2[5], payload_configuration().mass / single_configuration().mass, 1e-12);
}

TEST(FreeFlyerModel, RejectsBadParametersWithTheFieldNamed) {
  const FreeFlyerModel model(6);
  const RigidAssembly a = single_configuration();
  std::vector<double> p = model.parameters(a);
  p[FreeFlyerModel::kMass] = -1.0;
  try {
    model.validate_parameters(p);
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "parameters.mass");
  }
  p = model.parameters(a);
  p[FreeFlyerModel::kInertia + 8] = -0.1;  // Jzz < 0
  try {
    model.validate_parameters(p);
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "parameters.inertia");
  }
  p = model.parameters(a);
  p[FreeFlyerModel::kActuation + 3] = NAN;
  try {
    model.validate_parameters(p);
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "parameters[" + std::to_string(FreeFlyerModel::kActuation + 3) + "]");
  }
  EXPECT_THROW((void)model.parameters(formation_configuration()), core::ValidationError);
  EXPECT_THROW(FreeFlyerModel(0), core::ValidationError);
}

TEST(FreeFlyerModel, NamesStatesAndInputs) {
  const FreeFlyerModel model = FreeFlyerModel::for_assembly(formation_configuration());
  EXPECT_EQ(model.nu(), 12);
  EXPECT_EQ(model.input_names()[6], "cobot2.f1");
  EXPECT_EQ(model.state_names()[6], "qw");
  EXPECT_EQ(model.ndx(), 12);
}

}  // namespace
}  // namespace ocplab::problems::freeflyer

namespace ocplab::problems::freeflyer {
namespace {

TEST(FreeFlyerModel, AnalyticJacobianEqualsAd) {
  std::mt19937 rng(31);
  std::normal_distribution<double> n;
  for (const std::string& name : configuration_names()) {
    const RigidAssembly a = configuration_by_name(name);
    const FreeFlyerModel model = FreeFlyerModel::for_assembly(a);
    const std::vector<double> p = model.parameters(a);
    const std::vector<std::vector<int>> pattern = model.analytic_jacobian_pattern();
    ASSERT_EQ(pattern.size(), 13u);
    for (int k = 0; k < 20; ++k) {
      Eigen::VectorXd x(13);
      for (int i = 0; i < 13; ++i) x[i] = n(rng);
      if (k % 2 == 0) x.segment<4>(6).normalize();  // also off the unit sphere: the model is defined there too
      const Eigen::VectorXd u = Eigen::VectorXd::Random(model.nu());
      Eigen::VectorXd f_ad(13), f_an(13);
      Eigen::MatrixXd fx_ad(13, 13), fu_ad(13, model.nu()), fx_an(13, 13), fu_an(13, model.nu());
      model.jacobian(x, u, p, f_ad, fx_ad, fu_ad);
      ASSERT_TRUE(model.analytic_jacobian(x, u, p, f_an, fx_an, fu_an));
      EXPECT_LT((f_ad - f_an).cwiseAbs().maxCoeff(), 1e-14) << name;
      EXPECT_LT((fx_ad - fx_an).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, fx_ad.cwiseAbs().maxCoeff())) << name;
      EXPECT_LT((fu_ad - fu_an).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, fu_ad.cwiseAbs().maxCoeff())) << name;
      // The declared sparsity covers every nonzero of the AD Jacobian.
      Eigen::MatrixXd outside = fx_ad;
      for (std::size_t r = 0; r < pattern.size(); ++r)
        for (int c : pattern[r]) outside(static_cast<Eigen::Index>(r), c) = 0.0;
      EXPECT_EQ(outside.cwiseAbs().maxCoeff(), 0.0) << name;
    }
  }
}

}  // namespace
}  // namespace ocplab::problems::freeflyer

namespace ocplab::problems::freeflyer {
namespace {

TEST(FreeFlyerModel, VariationalRk4SensitivitiesEqualAdThroughRk4AndDoNotAllocate) {
  // Both variational paths: the fixed-size one (nx 13, nu 6 and 12) and the generic one.
  std::mt19937 rng(32);
  for (const std::string name : {"single", "formation"})
  for (const bool fixed : {true, false}) {
    SCOPED_TRACE(name + (fixed ? " fixed-size" : " generic"));
    const RigidAssembly a = configuration_by_name(name);
    const FreeFlyerModel model = FreeFlyerModel::for_assembly(a);
    const std::vector<double> p = model.parameters(a);
    for (int substeps : {1, 3}) {
      integrators::Rk4 ad(model, {.substeps = substeps, .sensitivities = integrators::Sensitivities::ad});
      integrators::Rk4 var(model, {.substeps = substeps,
                                   .sensitivities = integrators::Sensitivities::variational,
                                   .fixed_size_kernels = fixed});
      const int nu = model.nu();
      const Eigen::VectorXd x = random_state(rng);
      const Eigen::VectorXd u = 0.5 * Eigen::VectorXd::Random(nu);
      Eigen::VectorXd x1(13), x2(13);
      Eigen::MatrixXd a1(13, 13), b1(13, nu), a2(13, 13), b2(13, nu);
      ad.step_with_sensitivities(x, u, p, 0.1, x1, a1, b1);
      long allocations = 0;
      {
        const ocplab::testing::AllocationScope scope;
        var.step_with_sensitivities(x, u, p, 0.1, x2, a2, b2);
        allocations = scope.count();
      }
      if (ocplab::testing::allocation_counting_available()) {
        EXPECT_EQ(allocations, 0);
      }
      EXPECT_LT((x1 - x2).cwiseAbs().maxCoeff(), 1e-14) << name;
      EXPECT_LT((a1 - a2).cwiseAbs().maxCoeff(), 1e-12) << name << " substeps " << substeps;
      EXPECT_LT((b1 - b2).cwiseAbs().maxCoeff(), 1e-12) << name << " substeps " << substeps;
    }
  }
}

}  // namespace
}  // namespace ocplab::problems::freeflyer
