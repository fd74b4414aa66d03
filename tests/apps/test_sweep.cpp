// ocplab sweep: grid expansion, overrides through the strict loader, shards and their merge.
#include <gtest/gtest.h>

#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "control/sweep.hpp"
#include "core/validation.hpp"

namespace ocplab::control {
namespace {

namespace fs = std::filesystem;

problems::Scenario step() { return problems::load_scenario(problems::resolve_scenario("step")); }

std::string field_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const core::ValidationError& e) {
    return e.field();
  }
  return "(no error)";
}

TEST(Sweep, GridIsTheCartesianProductLastAxisFastest) {
  const std::vector<SweepAxis> axes = parse_sets({"controller.N=10,20,40", "simulation.delay=zero,measured"});
  ASSERT_EQ(axes.size(), 2u);
  EXPECT_EQ(axes[0].values, (std::vector<std::string>{"10", "20", "40"}));
  const std::vector<Overrides> grid = expand_grid(axes);
  ASSERT_EQ(grid.size(), 6u);
  EXPECT_EQ(grid[0], (Overrides{{"controller.N", "10"}, {"simulation.delay", "zero"}}));
  EXPECT_EQ(grid[1], (Overrides{{"controller.N", "10"}, {"simulation.delay", "measured"}}));
  EXPECT_EQ(grid[5], (Overrides{{"controller.N", "40"}, {"simulation.delay", "measured"}}));
  std::set<Overrides> distinct(grid.begin(), grid.end());
  EXPECT_EQ(distinct.size(), 6u);
  // Lists stay whole.
  EXPECT_EQ(parse_sets({"initial.p=[0,0,5],[0,1,5]"})[0].values, (std::vector<std::string>{"[0,0,5]", "[0,1,5]"}));
}

TEST(Sweep, ShardsPartitionTheGrid) {
  for (int m = 1; m <= 4; ++m) {
    std::vector<int> count(11, 0);
    for (int k = 1; k <= m; ++k) {
      EXPECT_EQ(parse_shard(std::to_string(k) + "/" + std::to_string(m)), std::make_pair(k, m));
      for (int i = 0; i < 11; ++i) count[static_cast<std::size_t>(i)] += i % m == k - 1;
    }
    for (int c : count) EXPECT_EQ(c, 1);  // every point exactly once
  }
  for (const char* bad : {"0/2", "3/2", "1", "a/b", "1/2x"}) EXPECT_EQ(field_of([&] { (void)parse_shard(bad); }), "--shard") << bad;
}

TEST(Sweep, OverridesGoThroughTheStrictLoader) {
  const problems::Scenario s = apply_overrides(step(), {{"controller.N", "40"}, {"controller.W_p", "7"}});
  EXPECT_EQ(s.controller.N, 40);
  EXPECT_EQ(s.controller.W_p, 7.0);
  EXPECT_EQ(s.controller.W_pN, 20.0);  // step.yaml gives W_pN itself
  // A file that leaves W_pN to its default: it follows the overridden W_p.
  const std::string path = ::testing::TempDir() + "/follow.yaml";
  std::ofstream(path) << "model: {family: freeflyer, configuration: single}\ninitial: {p: [0, 0, 5]}\n"
                         "cost: {weights: {p: 1}}\ncontroller: {W_p: 3}\n";
  const problems::Scenario f = apply_overrides(problems::load_scenario(path), {{"controller.W_p", "9"}});
  EXPECT_EQ(f.controller.W_p, 9.0);
  EXPECT_EQ(f.controller.W_pN, 9.0);
  EXPECT_EQ(s.file, step().file);
  EXPECT_EQ(field_of([] { (void)apply_overrides(step(), {{"controller.Nn", "4"}}); }), "--set controller.Nn");
  EXPECT_EQ(field_of([] { (void)apply_overrides(step(), {{"controller.N", "0"}}); }), "--set controller.N");
  EXPECT_EQ(field_of([] { (void)apply_overrides(step(), {{"nosuch.key", "1"}}); }), "--set nosuch.key");
  EXPECT_EQ(field_of([] { (void)apply_overrides(step(), {{"controller.N.x", "1"}}); }), "--set controller.N.x");
  EXPECT_EQ(field_of([] { (void)parse_sets({"controller.N"}); }), "--set");
  EXPECT_EQ(field_of([] { (void)parse_sets({"a=1", "a=2"}); }), "--set a");
}

using testing::call;
using testing::CommandCall;
using testing::IsBadInput;

/// `ocplab sweep SCENARIO --set ... [--shard K/M] --jobs JOBS --out OUT`.
CommandCall sweep(const std::string& scenario, const std::vector<std::string>& sets, const std::string& out,
                  int jobs = 1, const std::string& shard = "1/1") {
  apps::SweepArgs a;
  a.scenario = scenario;
  a.sets = sets;
  a.out = out;
  a.jobs = jobs;
  a.shard = shard;
  return call(apps::run_sweep, a);
}

CommandCall merge(const std::vector<std::string>& dirs, const std::string& out) {
  apps::SweepMergeArgs a;
  a.dirs = dirs;
  a.out = out;
  return call(apps::run_sweep_merge, a);
}

CommandCall report(const std::string& dir) {
  apps::ReportArgs a;
  a.dir = dir;
  return call(apps::run_report, a);
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

std::vector<std::string> split(const std::string& row) {
  std::vector<std::string> out(1);
  for (const char c : row) {
    if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

TEST(SweepCommand, ShardsRunEachPointOnceAndMergeIntoTheWholeGrid) {
  const std::string root = ocplab::testing::fresh_directory("sweep_cli");
  const std::string scenario = root + "/tiny.yaml";
  std::ofstream(scenario) << "name: tiny\nmodel: {family: freeflyer, configuration: single}\n"
                             "horizon: {knots: 21, dt: 0.1}\ninitial: {p: [0, 0, 5]}\n"
                             "cost: {weights: {p: 1, u: 1}}\n"
                             "simulation: {reference: setpoint, duration: 1, delay: zero}\n";
  const std::vector<std::string> sets = {"controller.N=5,10,20", "controller.W_p=1,20"};
  for (int k = 1; k <= 2; ++k) {
    const std::string out = root + "/shard" + std::to_string(k);
    const CommandCall r = sweep(scenario, sets, out, 2, std::to_string(k) + "/2");
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(r.out, "sweep tiny: 6 points (shard " + std::to_string(k) + "/2: 3 here), 2 jobs -> " + out +
                         "\n3 points run, 0 not successful; wrote " + out + "/sweep.csv and sweep.json\n");
  }
  EXPECT_EQ(lines(root + "/shard1/sweep.csv").size(), 1u + 3u);  // points 0, 2, 4
  EXPECT_EQ(lines(root + "/shard2/sweep.csv").size(), 1u + 3u);  // points 1, 3, 5
  EXPECT_TRUE(fs::exists(root + "/shard1/point_4/summary.json"));
  EXPECT_FALSE(fs::exists(root + "/shard1/point_1"));
  const CommandCall m = merge({root + "/shard1", root + "/shard2"}, root + "/all");
  ASSERT_EQ(m.exit_code, 0) << m.out << m.err;
  EXPECT_EQ(m.out, "merged 2 shards (6 points) into " + root + "/all/sweep.csv\n");
  const std::vector<std::string> all = lines(root + "/all/sweep.csv");
  ASSERT_EQ(all.size(), 7u);
  EXPECT_EQ(all[0].rfind("index,controller.N,controller.W_p,status,", 0), 0u) << all[0];
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(all[static_cast<std::size_t>(i) + 1].rfind(std::to_string(i) + ",", 0), 0u) << all[i + 1];
    EXPECT_NE(all[static_cast<std::size_t>(i) + 1].find(",success,"), std::string::npos) << all[i + 1];
  }
  EXPECT_NE(all[6].find("20,20,success"), std::string::npos);  // the last point: N 20, W_p 20
  // The sweep report: the figures against N, one line per W_p, and (where the
  // points' run directories are) their responses.
  const CommandCall rep = report(root + "/shard1");
  ASSERT_EQ(rep.exit_code, 0) << rep.out << rep.err;
  for (const char* f : {"sweep_figures.png", "sweep_figures.pdf", "sweep_responses.png", "index.html"})
    EXPECT_TRUE(fs::exists(root + "/shard1/report/" + f)) << f;
  ASSERT_EQ(report(root + "/all").exit_code, 0);
  EXPECT_TRUE(fs::exists(root + "/all/report/sweep_figures.png"));
  EXPECT_FALSE(fs::exists(root + "/all/report/sweep_responses.png"));  // the merge holds no point directories
  // One shard alone, or a shard twice, is not the whole grid.
  const CommandCall half = merge({root + "/shard1"}, root + "/half");
  EXPECT_EQ(half.exit_code, 2);
  EXPECT_NE(half.err.find("3 of 6 points missing (1, 3, 5)"), std::string::npos) << half.err;
  const CommandCall twice = merge({root + "/shard1", root + "/shard1", root + "/shard2"}, root + "/x");
  EXPECT_EQ(twice.exit_code, 2);
  EXPECT_NE(twice.err.find("was also run in"), std::string::npos) << twice.err;
  EXPECT_FALSE(fs::exists(root + "/half"));
  EXPECT_FALSE(fs::exists(root + "/x"));
}

TEST(SweepCommand, BadInputIsRejectedWithTheFieldNamedBeforeAnythingRuns) {
  const std::string root = ocplab::testing::fresh_directory("sweep_bad");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 1, delay: zero");
  const std::string out = root + "/out";
  // A bad key, or a bad value at any point of the shard: every point is built before any runs.
  EXPECT_TRUE(IsBadInput(sweep(scenario, {"controller.NN=1"}, out), "--set controller.NN"));
  EXPECT_TRUE(IsBadInput(sweep(scenario, {"controller.N=5,0"}, out), "--set controller.N"));
  EXPECT_TRUE(IsBadInput(sweep(scenario, {"controller.N"}, out), "--set"));
  EXPECT_TRUE(IsBadInput(sweep(scenario, {"controller.N=5"}, out, 1, "3/2"), "--shard"));
  EXPECT_TRUE(IsBadInput(sweep(scenario, {"controller.N=5"}, out, 0), "--jobs"));
  const CommandCall unknown = sweep("no_such_scenario", {"controller.N=5"}, out);
  EXPECT_TRUE(IsBadInput(unknown, "scenario"));
  EXPECT_NE(unknown.err.find("no file or shipped scenario 'no_such_scenario'"), std::string::npos) << unknown.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(SweepCommand, SchemesCompareOnTheSameScenario) {
  // The backend comparison: RTI, the SQP iterated to convergence and Ipopt at
  // every tick.  Without feedback delay, the two converged schemes fly the same
  // closed loop (they solve the same OCP at the same states).
  const std::string root = ocplab::testing::fresh_directory("sweep_schemes");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.3", "duration: 2, delay: zero");
  const CommandCall r = sweep(scenario, {"controller.scheme=rti,sqp,ipopt"}, root + "/out", 2);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::vector<std::string> rows = lines(root + "/out/sweep.csv");
  ASSERT_EQ(rows.size(), 4u);
  auto field = [&](const std::string& row, const std::string& name) {
    const std::vector<std::string> head = split(rows[0]), cells = split(row);
    const auto at = std::find(head.begin(), head.end(), name) - head.begin();
    return cells.at(static_cast<std::size_t>(at));
  };
  for (std::size_t i = 1; i < rows.size(); ++i) EXPECT_EQ(field(rows[i], "status"), "success") << rows[i];
  const double sqp = std::stod(field(rows[2], "p_rms")), ipopt = std::stod(field(rows[3], "p_rms"));
  EXPECT_GT(sqp, 0.01);
  EXPECT_NEAR(ipopt, sqp, 1e-5 * sqp);
}

}  // namespace
}  // namespace ocplab::control
