#include "apps/model_report.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "problems/freeflyer/configurations.hpp"

namespace ocplab::apps {
namespace {

TEST(ModelReport, JsonCarriesTheDerivedAssembly) {
  const auto a = problems::freeflyer::formation_configuration();
  const nlohmann::json j = model_json("formation", a);
  EXPECT_DOUBLE_EQ(j["mass"].get<double>(), a.mass);
  EXPECT_EQ(j["com"].size(), 3u);
  EXPECT_EQ(j["inertia"].size(), 3u);
  EXPECT_DOUBLE_EQ(j["inertia"][1][1].get<double>(), a.inertia(1, 1));
  EXPECT_DOUBLE_EQ(j["lambda_rpm"].get<double>(), a.vehicles[0].design.lambda_rpm);
  ASSERT_EQ(j["vehicles"].size(), 2u);
  EXPECT_EQ(j["vehicles"][1]["name"], "cobot2");
  EXPECT_DOUBLE_EQ(j["vehicles"][1]["offset"][2].get<double>(), a.vehicles[1].offset.z());
  ASSERT_EQ(j["vehicles"][0]["actuation"].size(), 6u);
  ASSERT_EQ(j["vehicles"][0]["actuation"][0].size(), 6u);
  EXPECT_DOUBLE_EQ(j["vehicles"][0]["actuation"][3][4].get<double>(), a.vehicles[0].actuation(3, 4));
}

TEST(ModelReport, TextNamesEveryVehicleAndRow) {
  const std::string t = model_text("payload", problems::freeflyer::payload_configuration());
  EXPECT_NE(t.find("mass [kg]: 12.047"), std::string::npos) << t;
  EXPECT_NE(t.find("vehicle cobot1"), std::string::npos);
  EXPECT_NE(t.find("Mz"), std::string::npos);
}

// `ocplab model three_vehicle_transport` against a derivation by hand: three Space
// CoBots at the corners of a 0.8 m triangle and a 9 kg, 0.9 x 0.9 x 0.1 m cuboid
// 0.2 m below its centroid.  Composite mass, CoM and the parallel-axis sums are
// written out component by component; each vehicle's actuation is its own A_N
// (about its own CoM, the vehicle alone) with the moment rows shifted by r x F.
TEST(ModelReport, ThreeVehicleAssemblyMatchesAHandDerivation) {
  const ModelDescription d = describe_model("three_vehicle_transport");
  const nlohmann::json& p = d.json["properties"];
  const auto cobot = problems::freeflyer::space_cobot();
  const double mv = cobot.mass, mc = 9.0;
  const double s3 = std::sqrt(3.0);
  const double px[4] = {0.0, 0.0, 0.4 * s3, 0.4 / s3};  // cobot1, cobot2, cobot3, cuboid (assembly frame)
  const double py[4] = {-0.4, 0.4, 0.0, 0.0};
  const double pz[4] = {0.0, 0.0, 0.0, -0.2};
  const double m[4] = {mv, mv, mv, mc};
  const double total = 3.0 * mv + mc;
  const double cx = (mv * 0.4 * s3 + mc * 0.4 / s3) / total, cy = 0.0, cz = mc * -0.2 / total;
  EXPECT_NEAR(p["mass"].get<double>(), total, 1e-12);
  EXPECT_NEAR(p["com"][0].get<double>(), cx, 1e-12);
  EXPECT_NEAR(p["com"][1].get<double>(), cy, 1e-12);
  EXPECT_NEAR(p["com"][2].get<double>(), cz, 1e-12);
  // Own inertias: the vehicle's design J (eq. 5.9) and the cuboid's m/12 (b^2 + c^2, ...).
  Eigen::Matrix3d own[4] = {cobot.inertia, cobot.inertia, cobot.inertia, Eigen::Matrix3d::Zero()};
  own[3].diagonal() << mc / 12.0 * (0.81 + 0.01), mc / 12.0 * (0.81 + 0.01), mc / 12.0 * (0.81 + 0.81);
  Eigen::Matrix3d j = Eigen::Matrix3d::Zero();
  for (int b = 0; b < 4; ++b) {
    const double rx = px[b] - cx, ry = py[b] - cy, rz = pz[b] - cz;
    j += own[b];
    j(0, 0) += m[b] * (ry * ry + rz * rz);
    j(1, 1) += m[b] * (rx * rx + rz * rz);
    j(2, 2) += m[b] * (rx * rx + ry * ry);
    j(0, 1) -= m[b] * rx * ry;
    j(0, 2) -= m[b] * rx * rz;
    j(1, 2) -= m[b] * ry * rz;
  }
  j(1, 0) = j(0, 1);
  j(2, 0) = j(0, 2);
  j(2, 1) = j(1, 2);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(p["inertia"][r][c].get<double>(), j(r, c), 1e-12) << r << c;
  }
  const Eigen::MatrixXd alone = problems::freeflyer::actuation_matrix(cobot);
  ASSERT_EQ(p["vehicles"].size(), 3u);
  for (int v = 0; v < 3; ++v) {
    SCOPED_TRACE(v);
    const nlohmann::json& a = p["vehicles"][static_cast<std::size_t>(v)]["actuation"];
    const double rx = px[v] - cx, ry = py[v] - cy, rz = pz[v] - cz;
    for (int c = 0; c < 6; ++c) {
      const double fx = alone(0, c), fy = alone(1, c), fz = alone(2, c);
      const double expected[6] = {fx, fy, fz, alone(3, c) + ry * fz - rz * fy, alone(4, c) + rz * fx - rx * fz,
                                  alone(5, c) + rx * fy - ry * fx};
      for (int r = 0; r < 6; ++r) EXPECT_NEAR(a[r][c].get<double>(), expected[r], 1e-12) << r << c;
    }
  }
  EXPECT_NE(d.text.find("mass [kg]: 27.141"), std::string::npos) << d.text;
  EXPECT_NE(d.text.find("vehicle cobot3"), std::string::npos) << d.text;
  EXPECT_NE(d.text.find("configuration: formation (model.assembly)"), std::string::npos) << d.text;
  EXPECT_NE(d.text.find("inertia about the CoM"), std::string::npos) << d.text;
}

}  // namespace
}  // namespace ocplab::apps
