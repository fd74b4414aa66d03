// The plan cache's key is the hash of planning_yaml(): every planning input changes
// it, nothing else does.  The test walks every scalar of a scenario written out by
// scenario_yaml() (so a section or key added to the writer is covered without
// editing the test), changes it, reads the file back and compares keys.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <functional>
#include <map>
#include <set>

#include "control/plan_cache.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {
namespace {

const std::set<std::string> kPlanningSections = {"model", "horizon", "initial", "goal",
                                                 "cost",  "bounds",  "obstacles", "planner"};

/// Another value for a scalar: numbers move, flags flip, names take another
/// candidate; the caller tries them in order until the scenario still loads.
std::vector<std::string> other_values(const std::string& v) {
  if (v == "true") return {"false"};
  if (v == "false") return {"true"};
  try {
    std::size_t used = 0;
    const double x = std::stod(v, &used);
    if (used == v.size()) {
      std::vector<std::string> out;
      for (double y : {x + 0.5 * std::abs(x) + 0.125, x - 0.25 * std::abs(x) - 0.0625, x + 1.0, x * 0.999, x + 0.01}) {
        if (y != x) out.push_back(core::format_real(y));
      }
      return out;
    }
  } catch (const std::exception&) {
  }
  std::vector<std::string> out;
  for (const char* c : {"altro", "collocation", "single_shooting", "nmpc", "lqr_tracking", "raw", "dtheta", "payload",
                        "single", "rti", "sqp", "ipopt", "condensed", "central", "setpoint", "zero", "other"}) {
    if (v != c) out.emplace_back(c);
  }
  return out;
}

/// Every scalar of the document as (path, node).
void scalars(YAML::Node node, const std::string& path, std::vector<std::pair<std::string, YAML::Node>>& out) {
  if (node.IsScalar()) {
    out.emplace_back(path, node);
  } else if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      scalars(it->second, path.empty() ? it->first.as<std::string>() : path + "." + it->first.as<std::string>(), out);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) scalars(node[i], path + "[" + std::to_string(i) + "]", out);
  }
}

TEST(PlanCache, KeyFollowsEveryPlanningScalarAndNoOther) {
  const problems::Scenario base = problems::load_scenario(problems::resolve_scenario("obstacle"));
  YAML::Node doc = YAML::Load(problems::scenario_yaml(base));
  doc["planner"]["options"]["tol"] = "1e-8";  // options are planning inputs too
  // planner.soft prices the plan's constraints: a planning input.
  doc["planner"]["soft"]["obstacles"]["l1"] = "500";
  doc["planner"]["soft"]["obstacles"]["l2"] = "5";
  doc["planner"]["soft"]["state_bounds"]["l1"] = "50";
  doc["planner"]["soft"]["state_bounds"]["l2"] = "0.5";
  const std::string text = YAML::Dump(doc);
  const std::string key = plan_key(problems::load_scenario_from_string(text, "obstacle.yaml"));
  EXPECT_EQ(key.size(), 16u);

  std::vector<std::pair<std::string, YAML::Node>> leaves;
  scalars(YAML::Load(text), "", leaves);
  std::map<std::string, int> tested;  // top-level section -> scalars changed and reloaded
  std::vector<std::string> untested;
  for (std::size_t i = 0; i < leaves.size(); ++i) {
    const std::string& path = leaves[i].first;
    const std::string section = path.substr(0, path.find_first_of(".["));
    bool loaded = false;
    for (const std::string& value : other_values(leaves[i].second.Scalar())) {
      YAML::Node copy = YAML::Load(text);
      std::vector<std::pair<std::string, YAML::Node>> mine;
      scalars(copy, "", mine);
      mine[i].second = value;
      problems::Scenario changed;
      try {
        changed = problems::load_scenario_from_string(YAML::Dump(copy), "obstacle.yaml");
      } catch (const core::ValidationError&) {
        continue;  // not a valid scenario (a quaternion off unit norm, a start outside the bounds)
      }
      loaded = true;
      if (kPlanningSections.count(section)) {
        EXPECT_NE(plan_key(changed), key) << path << ": " << leaves[i].second.Scalar() << " -> " << value;
      } else {
        EXPECT_EQ(plan_key(changed), key) << path << " is not a planning input";
      }
      break;
    }
    if (loaded) {
      ++tested[section];
    } else {
      untested.push_back(path);
    }
  }
  for (const std::string& s : kPlanningSections) EXPECT_GT(tested[s], 0) << "no scalar of " << s << " was changed";
  for (const char* p : {"planner.soft.obstacles.l1", "planner.soft.state_bounds.l2"}) {
    EXPECT_TRUE(std::any_of(leaves.begin(), leaves.end(), [&](const auto& l) { return l.first == p; })) << p;
  }
  // controller.soft prices the NMPC's constraints only (it needs scheme rti or sqp, so it is
  // not among the leaves above, whose scheme changes): not a planning input.
  YAML::Node nmpc_soft = YAML::Load(text);
  nmpc_soft["controller"]["soft"]["obstacles"]["l1"] = "1000";
  nmpc_soft["controller"]["soft"]["state_bounds"]["l2"] = "10";
  EXPECT_EQ(plan_key(problems::load_scenario_from_string(YAML::Dump(nmpc_soft), "obstacle.yaml")), key);
  for (const char* s : {"controller", "simulation", "name"}) EXPECT_GT(tested[s], 0) << s;
  // A single scalar of a unit quaternion cannot change alone, and the model family has
  // no second name that reads this model section; everything else must have changed.
  for (const std::string& p : untested) {
    EXPECT_TRUE(p == "model.family" || p.find(".q[") != std::string::npos) << p << " was never changed";
  }
}

}  // namespace
}  // namespace ocplab::control
