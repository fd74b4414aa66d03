// A model family other than the free-flyer flies every closed-loop command end to
// end (issue: any family flies): the planar air-bearing slalom by name through
// `ocplab run`, a 2-point `sweep`, a 10-run `montecarlo` and a short `tune` (called
// in process), with its files named by its own state groups and inputs.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "problems/scenario.hpp"
#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"

namespace {

using ocplab::testing::call;
using ocplab::testing::CommandCall;
using ocplab::testing::fresh_directory;

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

nlohmann::json json_file(const std::string& path) { return nlohmann::json::parse(read(path)); }

int data_rows(const std::string& csv) {
  int lines = 0;
  for (char c : csv) lines += c == '\n';
  return lines - 1;
}

// Each test in its own directory with its own plan cache: ctest runs them in parallel.
std::string cache(const std::string& dir) { return dir + "/cache"; }

TEST(PlanarCli, RunFliesTheSlalomByNameWithItsOwnColumns) {
  const std::string dir = fresh_directory("planar_run"), out = dir + "/run";
  ocplab::apps::RunArgs a;
  a.scenario = "planar_slalom";
  a.out = out;
  a.plan_cache = cache(dir);
  const CommandCall r = call(ocplab::apps::run_run, a);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json s = json_file(out + "/summary.json");
  EXPECT_EQ(s["status"], "success");
  EXPECT_EQ(s["steps"], 200);
  for (const char* key : {"p_rms", "att_max", "v_rms", "yaw_rate_max"}) EXPECT_TRUE(s["tracking"].contains(key)) << key;
  EXPECT_FALSE(s["tracking"].contains("w_rms"));
  EXPECT_LT(s["tracking"]["p_max"].get<double>(), 0.02);
  EXPECT_GT(s["min_obstacle_clearance_m"].get<double>(), -1e-3);
  EXPECT_EQ(s["scene"]["input_unit"], "");
  const std::string steps = read(out + "/steps.csv");
  const std::string header = steps.substr(0, steps.find('\n'));
  EXPECT_NE(header.find(",px,py,yaw,vx,vy,yaw_rate,"), std::string::npos) << header;
  EXPECT_NE(header.find(",e_p,e_att,e_v,e_yaw_rate,u1,"), std::string::npos) << header;
  EXPECT_EQ(header.find("rpm"), std::string::npos) << header;
  EXPECT_EQ(data_rows(steps), 200);
}

TEST(PlanarCli, TwoPointSweepRunsBothHorizons) {
  const std::string dir = fresh_directory("planar_sweep"), out = dir + "/sweep";
  ocplab::apps::SweepArgs a;
  a.scenario = "planar_slalom";
  a.sets = {"controller.N=10,30"};
  a.jobs = 2;
  a.out = out;
  a.plan_cache = cache(dir);
  const CommandCall r = call(ocplab::apps::run_sweep, a);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const std::string csv = read(out + "/sweep.csv");
  EXPECT_EQ(data_rows(csv), 2) << csv;
  EXPECT_EQ(csv.find("failed"), std::string::npos) << csv;
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(json_file(out + "/point_" + std::to_string(i) + "/summary.json")["status"], "success");
  }
}

TEST(PlanarCli, TenRunMonteCarloEndsEveryRunWithoutCrashOrSilentNan) {
  const std::string dir = fresh_directory("planar_montecarlo"), out = dir + "/montecarlo";
  ocplab::apps::MonteCarloArgs a;
  a.scenario = "planar_slalom";
  a.runs = 10;
  a.jobs = 2;
  a.seed = 3;
  a.out = out;
  a.plan_cache = cache(dir);
  const CommandCall r = call(ocplab::apps::run_montecarlo, a);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  // Without a terminal, a progress line every tenth of the campaign.
  for (int done = 1; done <= 10; ++done) {
    EXPECT_NE(r.out.find("  " + std::to_string(done) + " / 10 runs\n"), std::string::npos) << done << r.out;
  }
  const nlohmann::json s = json_file(out + "/montecarlo_summary.json");
  EXPECT_EQ(s["runs"], 10);
  EXPECT_EQ(s["crashes"], 0);
  EXPECT_EQ(s["silent_nan"], 0);
  int counted = 0;
  for (const auto& [status, n] : s["status_counts"].items()) counted += n.get<int>();
  EXPECT_EQ(counted, 10);
  EXPECT_EQ(data_rows(read(out + "/runs.csv")), 10);
}

TEST(PlanarCli, TuneImprovesOrKeepsTheTrackingMetric) {
  const std::string dir = fresh_directory("planar_tune"), out = dir + "/tune";
  ocplab::apps::TuneArgs a;
  a.scenario = "planar_slalom";
  a.params = {"controller.W_p"};
  a.max_evals = 4;
  a.out = out;
  a.plan_cache = cache(dir);
  const CommandCall r = call(ocplab::apps::run_tune, a);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.rfind("tune planar_slalom: 1 weights, bobyqa, metric tracking, at most 4 closed-loop runs\n", 0), 0u)
      << r.out;
  EXPECT_NE(r.out.find("\n    0  J "), std::string::npos) << r.out;
  const nlohmann::json t = json_file(out + "/tune.json");
  ASSERT_TRUE(t["best_metric"].is_number()) << t.dump();
  EXPECT_LE(t["best_metric"].get<double>(), t["baseline_metric"].get<double>());
  EXPECT_LT(t["baseline_metric"].get<double>(), 1e6);  // the baseline run flew (a failed run scores 1e6)
  // tune.csv: a row per evaluation; tuned.yaml: the scenario with the best weight.
  const std::string csv = read(out + "/tune.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "evaluation,controller.W_p,metric,status,p_rms,att_rms,energy");
  EXPECT_EQ(data_rows(csv), t["evaluations"].get<int>());
  EXPECT_LE(t["evaluations"].get<int>(), 4);
  const double best = t["params"][0]["best"].get<double>();
  EXPECT_NEAR(ocplab::problems::load_scenario(out + "/tuned.yaml").controller.W_p, best, 1e-9 * best);
}

}  // namespace
