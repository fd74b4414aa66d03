// ocplab montecarlo: deterministic draws, crash isolation, the figures of a run.
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <sys/wait.h>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"

#include "control/montecarlo.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

/// The shipped step as a 3 s set-point run (no plan needed).
Scenario short_step() {
  Scenario s = problems::load_scenario(problems::resolve_scenario("step"));
  s.simulation.reference = Scenario::Simulation::Reference::setpoint;
  s.simulation.duration = 3.0;
  return s;
}

TEST(MonteCarlo, DrawsAreDeterministicPerSeedAndRun) {
  const Scenario s = short_step();
  const control::Perturbation a = draw_perturbation(s, 7, 3, 0.025, 1.0);
  const control::Perturbation b = draw_perturbation(s, 7, 3, 0.025, 1.0);
  const control::Perturbation c = draw_perturbation(s, 7, 4, 0.025, 1.0);
  EXPECT_EQ(a.initial_error, b.initial_error);
  EXPECT_EQ(a.force, b.force);
  EXPECT_NE(a.initial_error, c.initial_error);
  ASSERT_EQ(a.faults.size(), 1u);
  EXPECT_EQ(a.faults[0].kind, b.faults[0].kind);
  EXPECT_EQ(a.faults[0].t_start, b.faults[0].t_start);
  // Within the documented ranges.
  int kinds[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < 400; ++i) {
    const control::Perturbation p = draw_perturbation(s, 1, i, 0.025, 0.5);
    EXPECT_GE(p.payload_scale, 0.7);
    EXPECT_LE(p.payload_scale, 1.3);
    for (const control::Fault& f : p.faults) {
      ++kinds[static_cast<int>(f.kind)];
      EXPECT_GE(f.t_start, 0.1 * 3.0 - 1e-9);
      EXPECT_LE(f.t_start, 0.7 * 3.0 + 0.1);
      EXPECT_GT(f.t_end, f.t_start);
      EXPECT_EQ(f.stall_s, 0.05);
    }
  }
  int faulted = 0;
  for (int k : kinds) {
    EXPECT_GT(k, 10);  // every kind drawn
    faulted += k;
  }
  EXPECT_GT(faulted, 140);  // about half of 400
  EXPECT_LT(faulted, 260);
}

TEST(MonteCarlo, EveryRunEndsWithAStatusAndACrashIsCountedNotFatal) {
  MonteCarloOptions o;
  o.runs = 4;
  o.jobs = 2;
  o.fault_probability = 1.0;
  o.child_hook = [](int index) {
    // SIGKILL: no handler can turn it into an exit (ASan would report a SIGSEGV and exit 1).
    if (index == 2) std::raise(SIGKILL);
  };
  std::vector<MonteCarloRun> runs;
  const nlohmann::json j = run_monte_carlo(short_step(), {}, o, &runs);
  ASSERT_EQ(runs.size(), 4u);
  EXPECT_EQ(j["runs"], 4);
  EXPECT_EQ(j["crashes"], 1);
  EXPECT_EQ(j["crashed_runs"][0]["index"], 2);
  EXPECT_NE(j["crashed_runs"][0]["message"].get<std::string>().find("signal 9"), std::string::npos);
  EXPECT_EQ(j["silent_nan"], 0);
  for (const MonteCarloRun& r : runs) {
    EXPECT_EQ(r.index, &r - runs.data());
    EXPECT_FALSE(r.status.empty());
    if (r.index == 2) continue;
    EXPECT_EQ(r.steps, 30) << r.status << " " << r.message;
    EXPECT_FALSE(r.fault.empty());
  }
  for (const char* key : {"status_counts", "fallback_steps", "recovery_steps", "tracking", "faults"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
}

TEST(MonteCarlo, SummaryOfARunCountsFallbacksRecoveryAndNan) {
  control::ExperimentResult r;
  r.status = core::Status::Success();
  for (int k = 0; k < 10; ++k) {
    control::LoopRecord rec;
    rec.t = 0.1 * k;
    rec.x = Eigen::VectorXd::Zero(13);
    rec.u = Eigen::VectorXd::Zero(6);
    rec.e_p = k >= 3 && k < 6 ? 0.2 : 0.01;  // the fault throws it off, it comes back at k = 6
    if (k >= 3 && k < 5) rec.step.source = backends::rti::ControlSource::shifted_previous;
    r.records.push_back(rec);
  }
  r.summary.error_labels = {"p"};
  r.summary.errors = {Stats{}};
  r.summary.errors[0].rms = 0.1;
  control::Perturbation p;
  control::Fault f;
  f.kind = control::Fault::Kind::qp_failure;
  f.t_start = 0.3;
  f.t_end = 0.5;
  p.faults = {f};
  const MonteCarloRun m = summarize_run(0, p, r, 0.05);
  EXPECT_EQ(m.fallback_steps, 2);
  EXPECT_EQ(m.fault, "qp_failure");
  EXPECT_TRUE(m.recovered);
  EXPECT_EQ(m.recovery_steps, 1);  // k = 5 is still off, k = 6 is back
  EXPECT_EQ(m.silent_nan, 0);
  r.records[7].u[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(summarize_run(0, p, r, 0.05).silent_nan, 1);
  for (auto& rec : r.records) {
    if (rec.t > 0.25) rec.e_p = 1.0;  // never back below 1.5x the error before the fault
  }
  const MonteCarloRun never = summarize_run(0, p, r, 0.05);
  EXPECT_FALSE(never.recovered);
  EXPECT_EQ(never.recovery_steps, -1);
}

TEST(MonteCarlo, SummaryOfARunCountsInfeasibleOpenLoopRelaxedAndSoftSteps) {
  control::ExperimentResult r;
  r.status = core::Status::Success();
  for (int k = 0; k < 8; ++k) {
    control::LoopRecord rec;
    rec.t = 0.1 * k;
    rec.x = Eigen::VectorXd::Zero(13);
    rec.u = Eigen::VectorXd::Zero(6);
    r.records.push_back(rec);
  }
  using backends::rti::ControlSource;
  r.records[1].step.source = ControlSource::shifted_previous;  // a NaN window: open loop, not infeasible
  r.records[1].step.status = core::StatusCode::nan_detected;
  r.records[2].step.source = ControlSource::shifted_previous;  // an infeasible QP flown open loop
  r.records[2].step.status = core::StatusCode::qp_infeasible;
  r.records[3].step.source = ControlSource::relaxed;
  r.records[3].step.max_slack = 0.02;
  r.records[4].step.max_slack = 0.3;
  r.records[5].step.max_slack = 0.5 * control::kSoftActiveSlack;  // below the threshold: not soft-active
  r.summary.error_labels = {"p"};
  r.summary.errors = {Stats{}};
  const MonteCarloRun m = summarize_run(0, control::Perturbation{}, r, 0.05);
  EXPECT_EQ(m.fallback_steps, 2);
  EXPECT_EQ(m.infeasible_open_loop_steps, 1);
  EXPECT_EQ(m.relaxed_steps, 1);
  EXPECT_EQ(m.soft_active_steps, 2);
  EXPECT_EQ(m.max_slack, 0.3);
  // The child's JSON carries them to the parent, and runs.csv has their columns.
  const std::string csv = control::monte_carlo_csv({m});
  EXPECT_NE(csv.find("infeasible_open_loop_steps,relaxed_steps,soft_active_steps,max_slack"), std::string::npos);
  EXPECT_NE(csv.find(",1,1,2,0.3,"), std::string::npos) << csv;
  const nlohmann::json j = control::monte_carlo_run_json(m);
  EXPECT_EQ(j.at("infeasible_open_loop_steps"), 1);
  EXPECT_EQ(j.at("max_slack"), 0.3);
}

TEST(MonteCarlo, BadOptionsNameTheField) {
  MonteCarloOptions o;
  o.runs = 0;
  try {
    (void)run_monte_carlo(short_step(), {}, o);
    FAIL();
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "runs");
  }
}

/// `ocplab montecarlo SCENARIO --seed SEED --out OUT` with the campaign options given.
testing::CommandCall montecarlo(const std::string& scenario, unsigned long long seed, const std::string& out,
                                int runs, int jobs, double fault_probability = 0.5,
                                std::optional<int> replay = std::nullopt) {
  apps::MonteCarloArgs a;
  a.scenario = scenario;
  a.seed = seed;
  a.out = out;
  a.runs = runs;
  a.jobs = jobs;
  a.fault_probability = fault_probability;
  a.replay = replay;
  return testing::call(apps::run_montecarlo, a);
}

/// `ocplab montecarlo SCENARIO --seed SEED --runs RUNS --shard SHARD --out OUT` (fault in every run).
testing::CommandCall montecarlo_shard(const std::string& scenario, unsigned long long seed, int runs,
                                      const std::string& shard, const std::string& out) {
  apps::MonteCarloArgs a;
  a.scenario = scenario;
  a.seed = seed;
  a.runs = runs;
  a.jobs = 2;
  a.fault_probability = 1.0;
  a.shard = shard;
  a.out = out;
  return testing::call(apps::run_montecarlo, a);
}

testing::CommandCall montecarlo_merge(const std::vector<std::string>& dirs, const std::string& out) {
  apps::MonteCarloMergeArgs a;
  a.dirs = dirs;
  a.out = out;
  return testing::call(apps::run_montecarlo_merge, a);
}

/// runs.csv's rows without the wall_time_s column (the only figure that depends on the clock).
std::vector<std::string> rows_without_wall_time(const std::string& file) {
  std::ifstream in(file);
  std::vector<std::string> rows;
  for (std::string line; std::getline(in, line);) {
    std::string row;
    std::size_t start = 0;
    for (int column = 0; start <= line.size(); ++column) {
      const std::size_t end = std::min(line.find(',', start), line.size());
      if (column != 12) row += line.substr(start, end - start) + ",";
      start = end + 1;
    }
    rows.push_back(row);
  }
  return rows;
}

/// montecarlo_summary.json without what depends on the clock (wall_time_s) or on the merge (merged_from).
nlohmann::json summary_figures(const std::string& dir) {
  std::ifstream in(dir + "/montecarlo_summary.json");
  nlohmann::json j = nlohmann::json::parse(in);
  j.erase("wall_time_s");
  j.erase("merged_from");
  return j;
}

TEST(MonteCarlo, ShardsPartitionTheRuns) {
  EXPECT_EQ(shard_runs(5, 1, 1), (std::vector<int>{0, 1, 2, 3, 4}));
  EXPECT_EQ(shard_runs(5, 2, 3), (std::vector<int>{1, 4}));
  EXPECT_EQ(shard_runs(5, 6, 7), std::vector<int>{});
  for (int m : {1, 3, 7}) {
    std::vector<int> all;
    for (int k = 1; k <= m; ++k) {
      for (int i : shard_runs(5, k, m)) all.push_back(i);
    }
    std::sort(all.begin(), all.end());
    EXPECT_EQ(all, (std::vector<int>{0, 1, 2, 3, 4})) << m;
  }
}

TEST(MonteCarloCommand, ShardsMergeIntoTheUnshardedCampaign) {
  // A 5-run campaign (a fault in every run, zero delay: nothing but wall_time_s depends on
  // the clock) run whole, and in M = 1, 3 and 7 shards (7 > 5: two shards are empty) merged:
  // runs.csv row for row and the summary's figures equal.
  namespace fs = std::filesystem;
  const std::string root = ocplab::testing::fresh_directory("mc_shards");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 2, delay: zero");
  const auto whole = montecarlo_shard(scenario, 3, 5, "1/1", root + "/whole");
  ASSERT_EQ(whole.exit_code, 0) << whole.out << whole.err;
  for (const char* f : {"runs.csv", "runs.jsonl", "montecarlo_summary.json"}) EXPECT_TRUE(fs::exists(root + "/whole/" + f));
  const nlohmann::json expected = summary_figures(root + "/whole");
  EXPECT_EQ(expected["shard"], "1/1");
  EXPECT_EQ(expected["shard_runs"], 5);
  EXPECT_EQ(expected["seed"], 3);
  for (const int m : {1, 3, 7}) {
    std::vector<std::string> dirs;
    for (int k = 1; k <= m; ++k) {
      const std::string shard = std::to_string(k) + "/" + std::to_string(m);
      const std::string out = root + "/m" + std::to_string(m) + "_k" + std::to_string(k);
      const auto r = montecarlo_shard(scenario, 3, 5, shard, out);
      ASSERT_EQ(r.exit_code, 0) << shard << r.out << r.err;
      const std::size_t here = shard_runs(5, k, m).size();
      if (m > 1) {
        EXPECT_EQ(r.out.rfind("montecarlo tiny: 5 runs (shard " + shard + ": " + std::to_string(here) +
                                  " here), seed 3, 2 jobs -> " + out + "\n",
                              0),
                  0u)
            << r.out;
      }
      const nlohmann::json s = summary_figures(out);
      EXPECT_EQ(s["shard"], shard);
      EXPECT_EQ(s["shard_runs"], here);
      EXPECT_EQ(s["runs"], 5);  // the campaign's, not the shard's
      EXPECT_EQ(rows_without_wall_time(out + "/runs.csv").size(), 1 + here);
      dirs.push_back(out);
    }
    const std::string merged = root + "/merged" + std::to_string(m);
    const auto r = montecarlo_merge(dirs, merged);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(r.out.rfind("merged " + std::to_string(m) + " shards (5 runs of tiny, seed 3) into " + merged + "\n", 0),
              0u)
        << r.out;
    EXPECT_EQ(rows_without_wall_time(merged + "/runs.csv"), rows_without_wall_time(root + "/whole/runs.csv")) << m;
    EXPECT_EQ(summary_figures(merged), expected) << m;
  }
}

TEST(MonteCarloCommand, MergeRefusesMissingRepeatedAndForeignShardsNamingThem) {
  namespace fs = std::filesystem;
  const std::string root = ocplab::testing::fresh_directory("mc_merge_bad");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 1, delay: zero");
  // Runs 0..4 in 3 shards: {0, 3}, {1, 4}, {2}.
  for (int k = 1; k <= 3; ++k) {
    const auto r = montecarlo_shard(scenario, 3, 5, std::to_string(k) + "/3", root + "/k" + std::to_string(k));
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  }
  const std::string k1 = root + "/k1", k2 = root + "/k2", k3 = root + "/k3";
  const std::string out = root + "/out";
  const auto missing = montecarlo_merge({k1, k3}, out);
  EXPECT_TRUE(testing::IsBadInput(missing, "montecarlo-merge"));
  EXPECT_NE(missing.err.find("2 of 5 runs missing (1, 4)"), std::string::npos) << missing.err;
  const auto repeated = montecarlo_merge({k1, k2, k3, k1}, out);
  EXPECT_TRUE(testing::IsBadInput(repeated, "montecarlo-merge"));
  EXPECT_NE(repeated.err.find("2 of 5 runs repeated (0, 3; run 0 in " + k1 + ", " + k1 + ")"), std::string::npos)
      << repeated.err;
  // Shards of other campaigns: the differing field is named.
  const auto other = [&](const std::string& name, const std::string& file, unsigned long long seed, int runs,
                         const std::string& shard) {
    const auto r = montecarlo_shard(file, seed, runs, shard, root + "/" + name);
    EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
    return root + "/" + name;
  };
  const auto foreign = [&](const std::string& dir, const std::string& field) {
    const auto r = montecarlo_merge({k1, k2, dir}, out);
    EXPECT_TRUE(testing::IsBadInput(r, field)) << dir;
    EXPECT_NE(r.err.find(dir + " is a shard of another campaign"), std::string::npos) << r.err;
  };
  foreign(other("seed4", scenario, 4, 5, "3/3"), "seed");
  foreign(other("runs6", scenario, 3, 6, "3/3"), "runs");
  fs::create_directories(root + "/goal");
  const std::string moved = ocplab::testing::write_setpoint_scenario(root + "/goal", "0.3", "duration: 1, delay: zero");
  foreign(other("goal", moved, 3, 5, "3/3"), "scenario_digest");
  apps::MonteCarloArgs a;
  a.scenario = scenario;
  a.seed = 3;
  a.runs = 5;
  a.fault_probability = 0.5;
  a.shard = "3/3";
  a.out = root + "/p05";
  ASSERT_EQ(testing::call(apps::run_montecarlo, a).exit_code, 0);
  foreign(a.out, "fault_probability");
  // Not a campaign directory, or a truncated one.
  EXPECT_TRUE(testing::IsBadInput(montecarlo_merge({k1, k2, root + "/none"}, out), root + "/none"));
  std::ofstream(k3 + "/runs.jsonl") << "";  // the summary says 1 run
  const auto truncated = montecarlo_merge({k1, k2, k3}, out);
  EXPECT_TRUE(testing::IsBadInput(truncated, k3 + "/runs.jsonl"));
  EXPECT_FALSE(fs::exists(out));  // nothing written by a refused merge
  EXPECT_TRUE(testing::IsBadInput(montecarlo_merge({}, out), "montecarlo-merge"));
}

TEST(MonteCarloCommand, BadShardIsRejectedNamingTheArgumentBeforeAnythingIsWritten) {
  namespace fs = std::filesystem;
  const std::string root = ocplab::testing::fresh_directory("mc_bad_shard");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 1, delay: zero");
  for (const char* bad : {"0/4", "5/4", "1/0", "abc", "1/4x", ""}) {
    const auto r = montecarlo_shard(scenario, 1, 4, bad, root + "/out");
    EXPECT_TRUE(testing::IsBadInput(r, "--shard")) << bad;
    EXPECT_EQ(r.out, "") << bad;
  }
  EXPECT_FALSE(fs::exists(root + "/out"));
  // The binary: exit code 2 and the argument named.
  const ocplab::testing::CliRun cli = ocplab::testing::run_cli("montecarlo " + scenario + " --runs 2 --shard 5/4 --out " +
                                                               root + "/out");
  EXPECT_EQ(cli.exit_code, 2) << cli.output;
  EXPECT_EQ(cli.output.rfind("ocplab: error: --shard: ", 0), 0u) << cli.output;
  EXPECT_FALSE(fs::exists(root + "/out"));
}

TEST(MonteCarloCommand, ReplayRepeatsOneRunOfTheCampaignWithItsFiles) {
  // A 3-run campaign with a fault in every run; run 1 replayed alone draws the same
  // perturbation and flies the same run (zero delay: nothing depends on the clock).
  namespace fs = std::filesystem;
  const std::string root = ocplab::testing::fresh_directory("mc_replay");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 2, delay: zero");
  const auto campaign = montecarlo(scenario, 5, root + "/campaign", 3, 2, 1.0);
  ASSERT_EQ(campaign.exit_code, 0) << campaign.out << campaign.err;
  const auto replay = montecarlo(scenario, 5, root + "/run1", 3, 2, 1.0, 1);
  ASSERT_EQ(replay.exit_code, 0) << replay.out << replay.err;
  EXPECT_EQ(replay.out.rfind("montecarlo tiny: replay of run 1, seed 5 -> " + root + "/run1\n", 0), 0u) << replay.out;
  for (const char* f : {"run.yaml", "summary.json", "steps.csv", "perturbation.json", "run.json"}) {
    EXPECT_TRUE(fs::exists(root + "/run1/" + f)) << f;
  }
  std::ifstream csv(root + "/campaign/runs.csv");
  std::string line;
  std::getline(csv, line);  // header
  std::getline(csv, line);  // run 0
  std::getline(csv, line);  // run 1
  std::ifstream in(root + "/run1/run.json");
  const nlohmann::json run = nlohmann::json::parse(in);
  EXPECT_EQ(run["index"], 1);
  const std::string expected = "1," + run["status"].get<std::string>() + "," + run["fault"].get<std::string>() + "," +
                               std::to_string(run["steps"].get<int>()) + "," +
                               std::to_string(run["fallback_steps"].get<int>()) + ",";
  EXPECT_EQ(line.substr(0, expected.size()), expected);
  std::ifstream pin(root + "/run1/perturbation.json");
  const nlohmann::json pert = nlohmann::json::parse(pin);
  const control::Perturbation drawn = draw_perturbation(problems::load_scenario(scenario), 5, 1, 0.025, 1.0);
  ASSERT_EQ(pert["faults"].size(), 1u);
  EXPECT_EQ(pert["faults"][0]["kind"], control::to_string(drawn.faults[0].kind));
  EXPECT_EQ(pert["faults"][0]["t_start"].get<double>(), drawn.faults[0].t_start);
  EXPECT_EQ(pert["initial_error"][4].get<double>(), drawn.initial_error[4]);

  EXPECT_TRUE(testing::IsBadInput(montecarlo(scenario, 5, root + "/bad", 3, 2, 1.0, -1), "replay"));
  EXPECT_FALSE(fs::exists(root + "/bad"));
}

TEST(MonteCarloCommand, BadInputIsRejectedWithTheFieldNamedBeforeAnythingIsWritten) {
  namespace fs = std::filesystem;
  const std::string root = ocplab::testing::fresh_directory("mc_bad");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 2");
  const testing::CommandCall unknown = montecarlo("no_such_scenario", 1, root + "/out", 3, 1);
  EXPECT_TRUE(testing::IsBadInput(unknown, "scenario"));
  EXPECT_NE(unknown.err.find("no file or shipped scenario 'no_such_scenario'"), std::string::npos) << unknown.err;
  EXPECT_TRUE(testing::IsBadInput(montecarlo(scenario + ".missing", 1, root + "/out", 3, 1), "scenario"));
  apps::MonteCarloArgs a;
  a.scenario = scenario;
  a.out = root + "/out";
  a.replay = 0;
  a.deadline_s = -1.0;
  EXPECT_TRUE(testing::IsBadInput(testing::call(apps::run_montecarlo, a), "deadline"));
  EXPECT_FALSE(fs::exists(root + "/out"));
  // Campaign options are checked before the header is printed or a directory made,
  // for a campaign and for a replay alike.
  const testing::CommandCall no_runs = montecarlo(scenario, 1, root + "/out", 0, 1);
  EXPECT_TRUE(testing::IsBadInput(no_runs, "runs"));
  EXPECT_EQ(no_runs.out, "");
  EXPECT_TRUE(testing::IsBadInput(montecarlo(scenario, 1, root + "/out", 3, 0), "jobs"));
  const testing::CommandCall replay = montecarlo(scenario, 1, root + "/out", 3, 1, 2.0, 0);
  EXPECT_TRUE(testing::IsBadInput(replay, "fault_probability"));
  EXPECT_EQ(replay.out, "");
  EXPECT_FALSE(fs::exists(root + "/out"));
}

}  // namespace
}  // namespace ocplab::control
