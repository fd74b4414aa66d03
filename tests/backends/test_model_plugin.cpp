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

// As the generated call list (problems/model_families.cpp.in) declares a family's
// registration: the guide's example must link against exactly this.
namespace ocplab::problems {
void register_model_family_cart();
}  // namespace ocplab::problems
namespace ocplab::testing {
void add_extending_guide_terms(ocplab::core::Ocp& ocp);
}  // namespace ocplab::testing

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

/// The lines of `text` with their leading and trailing blanks removed.
std::vector<std::string> stripped_lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string line; std::getline(ss, line);) {
    const auto first = line.find_first_not_of(" \t");
    const auto last = line.find_last_not_of(" \t\r");
    out.push_back(first == std::string::npos ? "" : line.substr(first, last - first + 1));
  }
  return out;
}

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

TEST(ExtendingGuide, EveryCodeBlockIsInTheCompiledExample) {
  const std::string guide = read_text(kRoot + "/docs/extending.md");
  const std::vector<std::string> example = stripped_lines(read_text(kRoot + "/tests/backends/extending_example.cpp"));
  ASSERT_FALSE(guide.empty());
  int blocks = 0;
  for (auto open = guide.find("```cpp\n"); open != std::string::npos; open = guide.find("```cpp\n", open + 1)) {
    const auto begin = open + 7;
    const auto close = guide.find("```", begin);
    ASSERT_NE(close, std::string::npos) << "unterminated block at offset " << open;
    std::vector<std::string> block = stripped_lines(guide.substr(begin, close - begin));
    while (!block.empty() && block.back().empty()) block.pop_back();
    ASSERT_FALSE(block.empty());
    const bool found = std::search(example.begin(), example.end(), block.begin(), block.end()) != example.end();
    EXPECT_TRUE(found) << "docs/extending.md block " << blocks + 1 << " (starting '" << block.front()
                       << "') is not in tests/backends/extending_example.cpp";
    ++blocks;
  }
  EXPECT_GE(blocks, 4);
}

TEST(ExtendingGuide, CartFamilyLinksAsGeneratedAndPlansOnBothTranscriptions) {
  static const bool registered = [] {
    problems::register_model_family_cart();
    return true;
  }();
  ASSERT_TRUE(registered);
  const problems::Scenario s = problems::load_scenario_from_string(
      "model: {family: cart, mass: 2.0}\nhorizon: {knots: 21, dt: 0.1}\ninitial: {p: [0]}\n"
      "goal: {p: [1], v: [0]}\ncost: {weights: {p: 1, v: 1, u: 0.1}}\n",
      "my_cart");
  EXPECT_EQ(s.model_family, "cart");
  const core::Ocp ocp = problems::build_planning_ocp(s);
  for (const char* t : {"multiple_shooting", "collocation"}) {
    auto solver = make_solver("ipopt", {.transcription = t});
    const OcpResult r = solver->solve(ocp, problems::initial_guess(s, ocp));
    ASSERT_TRUE(r.summary.status.ok()) << t << ": " << r.summary.brief_report();
    EXPECT_NEAR(r.trajectory.x(0, ocp.horizon()), 1.0, 1e-6) << t;
  }
  // The family's own check: a non-positive mass names the key.
  EXPECT_THROW((void)problems::load_scenario_from_string(
                   "model: {family: cart, mass: -1}\ninitial: {p: [0]}\ncost: {weights: {p: 1}}\n", "bad_cart"),
               core::ValidationError);
}

TEST(ExtendingGuide, CostTermAndConstraintAttachToAFreeFlyerOcp) {
  const problems::Scenario s = problems::load_scenario(problems::resolve_scenario("step"));
  core::Ocp ocp = problems::build_planning_ocp(s);
  const std::size_t costs = ocp.stage_costs().size(), constraints = ocp.path_constraints().size();
  testing::add_extending_guide_terms(ocp);
  EXPECT_NO_THROW(ocp.validate());
  EXPECT_EQ(ocp.stage_costs().size(), costs + 1);
  EXPECT_EQ(ocp.path_constraints().size(), constraints + 1);
}

}  // namespace
}  // namespace ocplab::backends
