// `ocplab plan` with planner.soft: a planar slalom whose obstacle is soft, planned by
// ipopt and altro.  A high price gives the hard plan (no slack, clear of the barrier),
// a low one cuts through the barrier, and plan.json reports the accepted violation
// (max_slack) apart from c_max; the brief report says it too.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/apps/command_call.hpp"

namespace {

using ocplab::apps::PlanArgs;
using ocplab::testing::call;
using ocplab::testing::CommandCall;

std::string write_soft_slalom(const std::string& name, const std::string& backend, double l1) {
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  FILE* f = std::fopen(path.c_str(), "w");
  std::fprintf(f,
               "name: %s\nmodel: {family: planar, mass: 10.0, inertia: 0.25, friction: 0.5, clearance_radius: 0.3}\n"
               "horizon: {knots: 41, dt: 0.5}\ninitial: {p: [0, 0], yaw: 0}\n"
               "goal: {p: [2, 1], yaw: 1.5707963267948966, v: [0, 0], yaw_rate: 0}\n"
               "cost: {type: lqr_tracking, weights: {p: 10, yaw: 10, v: 10, yaw_rate: 10, u: 1}}\n"
               "bounds: {u: [0, 0.5]}\nobstacles: [{center: [1.0, 0.6], radius: 0.2, margin: 0.1}]\n"
               "planner: {backend: %s, soft: {obstacles: {l1: %g, l2: 2}}}\n",
               name.c_str(), backend.c_str(), l1);
  std::fclose(f);
  return path;
}

nlohmann::json read_json(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "r");
  EXPECT_NE(f, nullptr) << path;
  if (f == nullptr) return nullptr;
  const auto j = nlohmann::json::parse(f);
  std::fclose(f);
  return j;
}

TEST(CliSoft, PlanHonoursPlannerSoftWithIpoptAndAltro) {
  for (const char* backend : {"ipopt", "altro"}) {
    SCOPED_TRACE(backend);
    for (const double l1 : {1e4, 0.5}) {
      SCOPED_TRACE(l1);
      const std::string name = std::string("soft_") + backend + (l1 > 1.0 ? "_high" : "_low");
      PlanArgs a;
      a.scenario = write_soft_slalom(name, backend, l1);
      a.out = ::testing::TempDir() + "/plan_" + name;
      const CommandCall r = call(ocplab::apps::run_plan, a);
      ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
      const nlohmann::json j = read_json(a.out + "/plan.json");
      EXPECT_EQ(j["status"], "success");
      EXPECT_EQ(j["backend"], backend);
      ASSERT_TRUE(j.contains("max_slack"));
      EXPECT_LE(j["c_max"].get<double>(), 1e-5);
      const double slack = j["max_slack"].get<double>(), clearance = j["min_obstacle_clearance_m"].get<double>();
      if (l1 > 1.0) {
        EXPECT_LE(slack, 1e-6);
        EXPECT_GE(clearance, -1e-5);
        EXPECT_EQ(r.out.find("max_slack"), std::string::npos) << r.out;
      } else {
        // Through the barrier (0.6 m around the post) by about 0.43 m.
        EXPECT_GT(slack, 0.1);
        EXPECT_LT(clearance, -0.3);
        EXPECT_NE(r.out.find(", max_slack "), std::string::npos) << r.out;
      }
    }
  }
}

}  // namespace
