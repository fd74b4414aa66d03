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

TEST(MonteCarloCommand, ChunksWithDistinctSeedsMergeIntoOneCampaign) {
  // Two 3-run campaigns (seeds 1 and 2) of a 2 s set-point step, joined by
  // reports/montecarlo_merge.py; a repeated seed is refused.
  const std::string root = ocplab::testing::fresh_directory("mc_chunks");
  const std::string scenario = ocplab::testing::write_setpoint_scenario(root, "0.2", "duration: 2");
  for (const unsigned long long seed : {1ULL, 2ULL}) {
    const std::string out = root + "/s" + std::to_string(seed);
    const auto r = montecarlo(scenario, seed, out, 3, 2);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    EXPECT_EQ(r.out.rfind("montecarlo tiny: 3 runs, seed " + std::to_string(seed) + ", 2 jobs -> " + out + "\n", 0), 0u)
        << r.out;
    EXPECT_NE(r.out.find("\nwrote " + out + "/montecarlo_summary.json and runs.csv\n"), std::string::npos) << r.out;
  }
  const std::string python = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  const std::string script = std::string(OCPLAB_TEST_SOURCE_DIR) + "/reports/montecarlo_merge.py";
  auto merge = [&](const std::string& dirs) {
    const ocplab::testing::CliRun r = ocplab::testing::run_command(python + " " + script + " " + dirs + " 2>&1");
    return std::make_pair(r.exit_code, r.output);
  };
  const auto [code, out] = merge(root + "/s1 " + root + "/s2");
  ASSERT_EQ(code, 0) << out;
  const nlohmann::json j = nlohmann::json::parse(out);
  EXPECT_EQ(j["runs"], 6);
  EXPECT_EQ(j["seeds"], nlohmann::json::array({1, 2}));
  EXPECT_EQ(j["crashes"], 0);
  EXPECT_EQ(j["silent_nan"], 0);
  int counted = 0;
  for (const auto& [status, n] : j["status_counts"].items()) counted += n.get<int>();
  EXPECT_EQ(counted, 6);
  EXPECT_EQ(j["p_max"]["count"], 6);
  // The merged maximum is the larger of the two campaigns' maxima, to runs.csv's
  // precision (6 significant digits: relative rounding up to 5e-6).
  double worst = 0.0;
  for (const char* d : {"/s1", "/s2"}) {
    std::ifstream in(root + d + "/montecarlo_summary.json");
    worst = std::max(worst, nlohmann::json::parse(in)["tracking"]["p_max"]["max"].get<double>());
  }
  EXPECT_NEAR(j["p_max"]["max"].get<double>(), worst, 5e-6 * worst);
  const auto [twice, why] = merge(root + "/s1 " + root + "/s1");
  EXPECT_EQ(twice, 2);
  EXPECT_NE(why.find("seed 1 appears twice"), std::string::npos) << why;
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
