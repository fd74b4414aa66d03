// ocplab compare / compare-merge: every case a row, unsupported combinations as rows with
// their reason, bad input named before anything runs, shards merging to the whole table,
// and --guess checked against the model and used by every backend.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>

#include "control/compare.hpp"
#include "core/validation.hpp"
#include "tests/apps/command_call.hpp"
#include "tests/support/cli_run.hpp"

namespace ocplab::control {
namespace {

namespace fs = std::filesystem;
using testing::call;
using testing::CommandCall;
using testing::IsBadInput;

/// The shipped swing-up on a coarse grid (21 knots of 0.1 s: still 2 s), as a file in `dir`.
std::string write_swingup(const std::string& dir) {
  const std::string path = dir + "/swing.yaml";
  std::ofstream(path) << "name: swing\nmodel: {family: cartpole}\nhorizon: {knots: 21, dt: 0.1}\n"
                         "initial: {p: [0], theta: [0]}\ngoal: {p: [1], theta: [3.141592653589793], v: [0], omega: [0]}\n"
                         "cost: {weights: {u: 1}}\nbounds: {p: [-2, 2], u: [-20, 20]}\n";
  return path;
}

/// A cart move without a terminal goal (so that rti takes it), 11 knots.
std::string write_push(const std::string& dir) {
  const std::string path = dir + "/push.yaml";
  std::ofstream(path) << "name: push\nmodel: {family: cartpole}\nhorizon: {knots: 11, dt: 0.1}\n"
                         "initial: {p: [0], theta: [0]}\n"
                         "cost: {weights: {p: 10, theta: 1, v: 1, omega: 1, u: 0.01}, reference: {p: [0.3]}}\n"
                         "bounds: {u: [-5, 5]}\n";
  return path;
}

apps::CompareArgs args_of(const std::vector<std::string>& scenarios, const std::string& backends, const std::string& out) {
  apps::CompareArgs a;
  a.scenarios = scenarios;
  a.backends = backends;
  a.out = out;
  return a;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::vector<std::string> lines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

TEST(Compare, TwoProblemsTwoBackendsWriteEveryRowAndUnsupportedOnesSayWhy) {
  const std::string root = ocplab::testing::fresh_directory("compare_rows");
  const std::string out = root + "/out";
  const CommandCall r = call(apps::run_compare, args_of({write_swingup(root), write_push(root)}, "ipopt,rti", out));
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const nlohmann::json doc = read_json(out + "/compare.json");
  const nlohmann::json& rows = doc["rows"];
  ASSERT_EQ(rows.size(), 4u) << doc.dump(1);
  ASSERT_EQ(lines(out + "/compare.csv").size(), 5u);
  EXPECT_EQ(lines(out + "/compare.csv")[0].rfind("index,scenario,solver,backend,transcription,status,", 0), 0u);
  const std::vector<std::pair<std::string, std::string>> expected = {
      {"swing", "ipopt/multiple_shooting"}, {"swing", "rti"}, {"push", "ipopt/multiple_shooting"}, {"push", "rti"}};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(rows[i]["index"], static_cast<int>(i));
    EXPECT_EQ(rows[i]["scenario"], expected[i].first);
    EXPECT_EQ(rows[i]["solver"], expected[i].second);
  }
  // rti takes no terminal goal: a row with the backend's own reason, not a failure.
  EXPECT_EQ(rows[1]["status"], "unsupported");
  EXPECT_NE(rows[1]["message"].get<std::string>().find("goal"), std::string::npos) << rows[1]["message"];
  EXPECT_EQ(rows[1]["plan"], "");
  for (const std::size_t i : {0u, 2u, 3u}) {
    const nlohmann::json& row = rows[i];
    EXPECT_EQ(row["status"], "success") << row.dump();
    EXPECT_TRUE(row["solved"].get<bool>()) << row.dump();
    EXPECT_LE(row["c_max"].get<double>(), kCompareFeasibilityTolerance);
    EXPECT_GT(row["iterations"].get<int>(), 0);
    EXPECT_FALSE(row["iterations_log"].empty()) << row["solver"];
    EXPECT_TRUE(row["iterations_log"].back().contains("primal_infeasibility"));
    EXPECT_LE(row["time_min_s"].get<double>(), row["time_median_s"].get<double>());
    EXPECT_LE(row["time_median_s"].get<double>(), row["time_max_s"].get<double>());
    EXPECT_TRUE(fs::exists(out + "/" + row["plan"].get<std::string>())) << row.dump();
    EXPECT_TRUE(row["clearance_m"].is_null());  // no obstacles
  }
  // push: the two converged solvers reach the same optimum; the gap is to the best of the scenario.
  EXPECT_NEAR(rows[2]["cost"].get<double>(), rows[3]["cost"].get<double>(),
              1e-5 * std::max(1.0, std::abs(rows[2]["cost"].get<double>())));
  for (const std::size_t i : {2u, 3u}) {
    EXPECT_GE(rows[i]["gap"].get<double>(), 0.0);
    EXPECT_EQ(rows[i]["optimum"], "best");
  }
  EXPECT_EQ(rows[0]["gap"].get<double>(), 0.0);  // the only solved row of swing
  ASSERT_EQ(doc["scenarios"].size(), 2u);
  EXPECT_EQ(doc["scenarios"][0]["unsupported"], 1);
  EXPECT_EQ(doc["scenarios"][0]["best_solver"], "ipopt/multiple_shooting");
  EXPECT_NE(r.out.find("swing: 1 of 2 solved (1 unsupported), best cost"), std::string::npos) << r.out;
  // The report: convergence per scenario, both profiles, the table.
  apps::ReportArgs rep;
  rep.dir = out;
  const CommandCall report = call(apps::run_report, rep);
  ASSERT_EQ(report.exit_code, 0) << report.out << report.err;
  for (const char* f : {"convergence_0_swing.png", "convergence_1_push.pdf", "performance_profiles.png"}) {
    EXPECT_TRUE(fs::exists(out + "/report/" + f)) << f;
  }
  std::ifstream index(out + "/report/index.html");
  const std::string page((std::istreambuf_iterator<char>(index)), std::istreambuf_iterator<char>());
  EXPECT_NE(page.find("<td>unsupported</td>"), std::string::npos);
  EXPECT_NE(page.find("performance_profiles.png"), std::string::npos);
}

TEST(Compare, BadBackendsTranscriptionsOptionsAndGuessesExitTwoNamingThem) {
  const std::string root = ocplab::testing::fresh_directory("compare_bad");
  const std::string push = write_push(root);
  const std::string out = root + "/out";
  const auto with = [&](auto change) {
    apps::CompareArgs a = args_of({push}, "ipopt,altro", out);
    change(a);
    return call(apps::run_compare, a);
  };
  const CommandCall backend = with([](apps::CompareArgs& a) { a.backends = "ipopt,snopt"; });
  EXPECT_TRUE(IsBadInput(backend, "--backends"));
  EXPECT_NE(backend.err.find("'snopt'"), std::string::npos) << backend.err;
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.backends = "ipopt,ipopt"; }), "--backends"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.backends = "ipopt,"; }), "--backends"));
  const CommandCall transcription = with([](apps::CompareArgs& a) { a.transcriptions = "ms,shooting"; });
  EXPECT_TRUE(IsBadInput(transcription, "--transcriptions"));
  EXPECT_NE(transcription.err.find("'shooting'"), std::string::npos) << transcription.err;
  // An unknown key, a bad value, a backend not compared, a malformed item.
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.options = {"altro.no_such_key=1"}; }),
                         "--option altro.no_such_key"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.options = {"ipopt.max_iter=-3"}; }),
                         "--option ipopt.max_iter"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.options = {"ipopt.no_such_ipopt_option=3"}; }),
                         "--option ipopt.no_such_ipopt_option"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) {
                           a.backends = "rti";
                           a.options = {"rti.max_iter=0"};
                         }),
                         "--option rti.max_iter"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.options = {"ipopt=3"}; }), "--option"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.repeat = 0; }), "--repeat"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.jobs = 0; }), "--jobs"));
  EXPECT_TRUE(IsBadInput(with([](apps::CompareArgs& a) { a.shard = "2/1"; }), "--shard"));
  // A guess of another model (its columns) or another grid (its knots), naming the file.
  const std::string other = root + "/other.csv";
  std::ofstream(other) << "t,px,py\n0,0,0\n0.1,0,0\n";
  const CommandCall columns = with([&](apps::CompareArgs& a) { a.guess = other; });
  EXPECT_TRUE(IsBadInput(columns, other + ":1"));
  EXPECT_NE(columns.err.find("column 2 is 'px', expected 'p'"), std::string::npos) << columns.err;
  const std::string short_plan = root + "/short.csv";
  std::ofstream(short_plan) << "t,p,theta,v,omega,force\n0,0,0,0,0,0\n0.1,0,0,0,0,0\n";
  EXPECT_TRUE(IsBadInput(with([&](apps::CompareArgs& a) { a.guess = short_plan; }), short_plan));
  EXPECT_FALSE(fs::exists(out));  // nothing is written before everything is checked
}

TEST(Compare, ShardsMergeToTheUnshardedTable) {
  const std::string root = ocplab::testing::fresh_directory("compare_shards");
  const std::vector<std::string> scenarios = {write_push(root)};
  apps::CompareArgs whole = args_of(scenarios, "ipopt,rti,nlopt-slsqp", root + "/whole");
  whole.transcriptions = "multiple_shooting,single_shooting";
  whole.jobs = 2;
  ASSERT_EQ(call(apps::run_compare, whole).exit_code, 0);
  std::vector<std::string> dirs;
  for (const char* shard : {"1/2", "2/2"}) {
    apps::CompareArgs a = whole;
    a.shard = shard;
    a.jobs = 1;
    a.out = root + "/shard" + std::string(1, shard[0]);
    const CommandCall r = call(apps::run_compare, a);
    ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
    dirs.push_back(a.out);
  }
  apps::CompareMergeArgs m;
  m.dirs = dirs;
  m.out = root + "/merged";
  const CommandCall merged = call(apps::run_compare_merge, m);
  ASSERT_EQ(merged.exit_code, 0) << merged.out << merged.err;
  const nlohmann::json a = read_json(root + "/whole/compare.json"), b = read_json(root + "/merged/compare.json");
  EXPECT_EQ(a["campaign"], b["campaign"]);
  ASSERT_EQ(a["rows"].size(), 5u);  // ipopt x 2, rti, slsqp x 2
  ASSERT_EQ(b["rows"].size(), a["rows"].size());
  // Everything but the clocks is the same.
  const auto untimed = [](nlohmann::json row) {
    for (const char* k : {"time_median_s", "time_min_s", "time_max_s"}) row.erase(k);
    for (nlohmann::json& it : row["iterations_log"]) it.erase("time_s");
    return row;
  };
  for (std::size_t i = 0; i < a["rows"].size(); ++i) {
    EXPECT_EQ(untimed(a["rows"][i]), untimed(b["rows"][i])) << i;
    const std::string plan = b["rows"][i]["plan"].get<std::string>();
    if (!plan.empty()) {
      EXPECT_TRUE(fs::exists(root + "/merged/" + plan)) << plan;
    }
  }
  EXPECT_EQ(a["scenarios"], b["scenarios"]);
  // One shard alone is not the campaign; a shard of another campaign is refused.
  m.dirs = {dirs[0]};
  m.out = root + "/half";
  const CommandCall half = call(apps::run_compare_merge, m);
  EXPECT_EQ(half.exit_code, 2);
  EXPECT_NE(half.err.find("cases missing"), std::string::npos) << half.err;
  apps::CompareArgs other = whole;
  other.repeat = 2;
  other.shard = "2/2";
  other.out = root + "/other";
  ASSERT_EQ(call(apps::run_compare, other).exit_code, 0);
  m.dirs = {dirs[0], other.out};
  m.out = root + "/mixed";
  EXPECT_TRUE(IsBadInput(call(apps::run_compare_merge, m), "campaign.repeat"));
  EXPECT_FALSE(fs::exists(root + "/half"));
  EXPECT_FALSE(fs::exists(root + "/mixed"));
}

TEST(Compare, PlanTakesAGuessCheckedAgainstTheModel) {
  const std::string root = ocplab::testing::fresh_directory("plan_guess");
  apps::PlanArgs a;
  a.scenario = write_push(root);
  a.backend = "ipopt";
  a.out = root + "/cold";
  const CommandCall cold = call(apps::run_plan, a);
  ASSERT_EQ(cold.exit_code, 0) << cold.out << cold.err;
  a.guess = root + "/cold/plan.csv";
  a.out = root + "/warm";
  const CommandCall warm = call(apps::run_plan, a);
  ASSERT_EQ(warm.exit_code, 0) << warm.out << warm.err;
  const nlohmann::json c = read_json(root + "/cold/plan.json"), w = read_json(root + "/warm/plan.json");
  EXPECT_NEAR(w["cost"].get<double>(), c["cost"].get<double>(), 1e-6 * std::abs(c["cost"].get<double>()));
  EXPECT_LT(w["iterations"].get<int>(), c["iterations"].get<int>());  // it starts at the optimum
  const std::string other = root + "/other.csv";
  std::ofstream(other) << "t,px,py\n0,0,0\n0.1,0,0\n";
  a.guess = other;
  a.out = root + "/bad";
  EXPECT_TRUE(IsBadInput(call(apps::run_plan, a), other + ":1"));
  EXPECT_FALSE(fs::exists(root + "/bad/plan.json"));
}

TEST(Compare, GuessFromTheBestPlanMakesTheSolversAgreeOnTheCartPole) {
  // The shipped swing-up (51 knots): from the straight-line guess the backends stop at
  // different local optima; from the best of their plans all three reach one optimum.
  const std::string root = ocplab::testing::fresh_directory("compare_guess");
  apps::CompareArgs a = args_of({"cartpole_swingup"}, "ipopt,altro,nlopt-slsqp", root + "/line");
  a.transcriptions = "multiple_shooting";  // one discretization of the dynamics: one NLP
  ASSERT_EQ(call(apps::run_compare, a).exit_code, 0);
  const nlohmann::json line = read_json(root + "/line/compare.json");
  const nlohmann::json& best = line["scenarios"][0];
  ASSERT_FALSE(best["best_solver"].is_null()) << line.dump(1);
  std::string best_plan;
  for (const nlohmann::json& row : line["rows"]) {
    if (row["solver"] == best["best_solver"]) best_plan = root + "/line/" + row["plan"].get<std::string>();
  }
  ASSERT_FALSE(best_plan.empty());
  a.guess = best_plan;
  a.out = root + "/warm";
  ASSERT_EQ(call(apps::run_compare, a).exit_code, 0);
  const nlohmann::json warm = read_json(root + "/warm/compare.json");
  ASSERT_EQ(warm["rows"].size(), 3u);
  ASSERT_EQ(warm["campaign"]["guess"]["file"], best_plan);
  double lowest = std::numeric_limits<double>::infinity();
  for (const nlohmann::json& row : warm["rows"]) {
    ASSERT_TRUE(row["solved"].get<bool>()) << row.dump();
    lowest = std::min(lowest, row["cost"].get<double>());
  }
  for (const nlohmann::json& row : warm["rows"]) {
    EXPECT_NEAR(row["cost"].get<double>(), lowest, 1e-4 * std::abs(lowest)) << row["solver"];
    EXPECT_EQ(row["optimum"], "best") << row["solver"];
  }
  EXPECT_TRUE(warm["scenarios"][0]["other_optima"].empty());
  // None of them left the plan for a worse point.
  EXPECT_LE(lowest, best["best_cost"].get<double>() * (1.0 + 1e-4));
}

}  // namespace
}  // namespace ocplab::control
