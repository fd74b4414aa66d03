#include "sim/plant_verification.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/validation.hpp"
#include "problems/freeflyer/configurations.hpp"
#include "problems/freeflyer/rotor_aero.hpp"

namespace ocplab::sim {
namespace {

namespace fr = problems::freeflyer;

TEST(PlantVerification, DefaultInputsCoverEachRotorAloneAllRotorsAndMixedPatterns) {
  const auto cases = default_verification_inputs(6);
  ASSERT_EQ(cases.size(), 2u * 6u + 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    for (std::size_t j = 0; j < 6; ++j) {
      EXPECT_EQ(cases[i][j], i == j ? 5000.0 : 0.0);
      EXPECT_EQ(cases[6 + i][j], i == j ? -5000.0 : 0.0);
    }
  }
  EXPECT_EQ(cases[12], std::vector<double>(6, 5000.0));
  EXPECT_EQ(cases[13], std::vector<double>(6, -5000.0));
  EXPECT_EQ(default_verification_inputs(12).size(), 30u);
}

TEST(PlantVerification, PlantAndModelAgreeWithoutDragForAllConfigurations) {
  for (const std::string& name : fr::configuration_names()) {
    const fr::RigidAssembly a = fr::configuration_by_name(name);
    const std::vector<AccelerationCheck> checks = verify_plant(a);
    ASSERT_EQ(checks.size(), static_cast<std::size_t>(2 * a.num_inputs() + 6)) << name;
    double largest = 0.0;
    for (const AccelerationCheck& c : checks) largest = std::max(largest, c.angular_model.norm());
    EXPECT_GT(largest, 0.1) << name;  // the cases do accelerate
    EXPECT_LT(max_linear_difference(checks), 1e-12) << name;
    EXPECT_LT(max_angular_difference(checks), 1e-12) << name;
  }
}

TEST(PlantVerification, AtRestDragChangesNothing) {
  VerifyOptions o;
  o.drag = true;
  o.velocity.setZero();
  o.angular_velocity.setZero();
  const std::vector<AccelerationCheck> checks = verify_plant(fr::formation_configuration(), o);
  EXPECT_LT(max_linear_difference(checks), 1e-12);
  EXPECT_LT(max_angular_difference(checks), 1e-12);
}

TEST(PlantVerification, WithDragTheDifferencesAreTheDragTerms) {
  for (const std::string& name : fr::configuration_names()) {
    const fr::RigidAssembly a = fr::configuration_by_name(name);
    VerifyOptions o;
    o.drag = true;
    o.attitude = Eigen::Vector4d(0.9, -0.2, 0.3, 0.1).normalized();
    const std::vector<AccelerationCheck> checks = verify_plant(a, o);
    EXPECT_GT(max_linear_difference(checks), 1e-5) << name;
    const fr::RotorAero aero = fr::space_cobot_rotor_aero();
    const Eigen::Matrix3d r = Eigen::Quaterniond(o.attitude[0], o.attitude[1], o.attitude[2], o.attitude[3])
                                  .toRotationMatrix();
    const Eigen::Vector3d w_world = r * o.angular_velocity;
    for (const AccelerationCheck& c : checks) {
      // Eqs. 5.18-5.19 in inertial axes, about the CoM.
      Eigen::Vector3d force = Eigen::Vector3d::Zero(), moment = Eigen::Vector3d::Zero();
      for (const fr::VehicleMount& m : a.vehicles) {
        for (std::size_t i = 0; i < m.design.rotors.size(); ++i) {
          const Eigen::Vector3d hub = r * (m.offset + m.rotation * m.design.rotors[i].position);
          const Eigen::Vector3d axis = r * m.rotation * m.design.rotors[i].axis;
          const Eigen::Vector3d vh = o.velocity + w_world.cross(hub);
          const Eigen::Vector3d perp = vh - vh.dot(axis) * axis;
          const double speed = std::abs(c.rpm[static_cast<std::size_t>(m.first_input) + i]);
          const Eigen::Vector3d fd = -speed * aero.drag_constant * perp;
          force += fd;
          moment += hub.cross(fd) + speed * aero.rolling_moment_constant * perp;
        }
      }
      EXPECT_LT((c.linear_difference() - force / a.mass).cwiseAbs().maxCoeff(), 1e-12) << name;
      EXPECT_LT((c.angular_difference() - a.inertia.inverse() * (r.transpose() * moment)).cwiseAbs().maxCoeff(), 1e-12)
          << name;
    }
  }
}

TEST(PlantVerification, InputsBeyondTheRotorLimitShowAsDifferences) {
  VerifyOptions o;
  o.inputs = {std::vector<double>(6, 12000.0)};
  const std::vector<AccelerationCheck> checks = verify_plant(fr::single_configuration(), o);
  ASSERT_EQ(checks.size(), 1u);
  // The plant clamps to 10000 rpm: its thrust is (10000/12000)^2 of the model's.
  EXPECT_NEAR(checks[0].linear_plant.norm() / checks[0].linear_model.norm(), 100.0 / 144.0, 1e-12);
}

TEST(PlantVerification, CsvHasAHeaderAndOneRowPerCase) {
  const std::vector<AccelerationCheck> checks = verify_plant(fr::single_configuration());
  std::ostringstream os;
  write_csv(os, checks);
  std::istringstream is(os.str());
  std::string line;
  std::getline(is, line);
  EXPECT_EQ(line.rfind("case,rpm_1,", 0), 0u);
  EXPECT_NE(line.find(",angular_diff_z"), std::string::npos);
  EXPECT_EQ(std::count(line.begin(), line.end(), ','), 1 + 6 + 18 - 1);
  int rows = 0;
  while (std::getline(is, line)) ++rows;
  EXPECT_EQ(rows, static_cast<int>(checks.size()));

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ocplab_test_plant_verification";
  std::filesystem::create_directories(dir);
  const std::string path = (dir / "verify.csv").string();
  write_csv(path, checks);
  std::ifstream f(path);
  std::stringstream content;
  content << f.rdbuf();
  EXPECT_EQ(content.str(), os.str());
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  std::filesystem::remove_all(dir);
  EXPECT_THROW(write_csv((dir / "missing" / "x.csv").string(), checks), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir));
}

TEST(PlantVerification, BadOptionsAreRejectedWithTheFieldNamed) {
  const auto message = [](const VerifyOptions& o) {
    try {
      verify_plant(fr::single_configuration(), o);
    } catch (const core::ValidationError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  VerifyOptions o;
  o.inputs = {std::vector<double>(5, 0.0)};
  EXPECT_EQ(message(o), "inputs[0]: expected 6 rotor speeds (got 5)");
  o.inputs = {std::vector<double>(6, 0.0), std::vector<double>(6, 0.0)};
  o.inputs[1][2] = std::nan("");
  EXPECT_EQ(message(o), "inputs[1][2]: must be finite (got nan)");
  o = VerifyOptions{};
  o.attitude = Eigen::Vector4d(2.0, 0.0, 0.0, 0.0);
  EXPECT_EQ(message(o), "attitude: not a unit quaternion (norm 2)");
  o = VerifyOptions{};
  o.velocity[0] = std::nan("");
  EXPECT_EQ(message(o), "velocity[0]: must be finite (got nan)");
}

}  // namespace
}  // namespace ocplab::sim
