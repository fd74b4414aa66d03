#include "apps/model_report.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace ocplab::apps
