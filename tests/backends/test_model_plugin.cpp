// The planar air-bearing family (problems/models/planar.cpp) plugs into the
// backends without any change outside its own file.
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "backends/solver.hpp"
#include "problems/scenario.hpp"

namespace ocplab::backends {
namespace {

const std::string kRoot = OCPLAB_TEST_SOURCE_DIR;

TEST(ModelPlugin, PlanarFamilyPlansWithIpoptFromItsOwnScenarioFile) {
  const problems::Scenario s = problems::load_scenario(kRoot + "/problems/models/scenarios/planar_slalom.yaml");
  EXPECT_EQ(s.model_family, "planar");
  const core::Ocp ocp = problems::build_planning_ocp(s);
  for (const char* t : {"multiple_shooting", "collocation"}) {
    auto solver = make_solver("ipopt", {.transcription = t});
    const OcpResult r = solver->solve(ocp, problems::initial_guess(s, ocp));
    ASSERT_TRUE(r.summary.status.ok()) << t << ": " << r.summary.brief_report();
    EXPECT_LE(r.summary.c_max, 1e-6) << t;
    EXPECT_GE(ocp.min_obstacle_clearance(r.trajectory.x), -1e-6) << t;
    EXPECT_NEAR(r.trajectory.x(2, ocp.horizon()), s.goal_state[2], 1e-6) << t;
  }
}

TEST(ModelPlugin, NoFileOutsideTheFamilyKnowsThePlanarModel) {
  // Every line of the framework's code that names the family would be a change
  // that adding it required.
  for (const char* dir : {"core", "integrators", "backends", "sim", "control", "apps", "problems"}) {
    for (const auto& entry : std::filesystem::recursive_directory_iterator(kRoot + "/" + dir)) {
      if (!entry.is_regular_file()) continue;
      if (entry.path().string().find("/problems/models/") != std::string::npos) continue;  // the family itself
      const std::string ext = entry.path().extension().string();
      if (ext != ".cpp" && ext != ".hpp" && ext != ".txt" && ext != ".in") continue;
      std::ifstream in(entry.path());
      std::stringstream text;
      text << in.rdbuf();
      // "planar" at the start of a word (also planar_slalom), in any case; "PlanArgs" is
      // not the family.  (No std::regex: GCC 12 warns inside it under the sanitizers.)
      std::string lower = text.str();
      std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
      bool named = false;
      for (auto at = lower.find("planar"); at != std::string::npos && !named; at = lower.find("planar", at + 1)) {
        const bool word_start = at == 0 || !(std::isalnum(static_cast<unsigned char>(lower[at - 1])) || lower[at - 1] == '_');
        named = word_start && lower.compare(at + 6, 2, "gs") != 0;
      }
      EXPECT_FALSE(named) << entry.path();
    }
  }
}

}  // namespace
}  // namespace ocplab::backends
