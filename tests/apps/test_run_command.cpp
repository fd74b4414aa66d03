// `ocplab run` and `ocplab report` end to end, called in process (run_run, run_report):
// the files of a run, the plan cache, a failed run, bad input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <string>

#include "tests/apps/command_call.hpp"

#include "backends/qp/qp_json.hpp"
#include "backends/qp/structured_ipm.hpp"
#include "control/plan_cache.hpp"
#include "control/run_output.hpp"
#include "problems/scenario.hpp"

namespace {

namespace fs = std::filesystem;

using ocplab::testing::call;
using ocplab::testing::CommandCall;
using ocplab::testing::IsBadInput;

/// `ocplab run SCENARIO --out OUT [--plan-cache CACHE] [--plan PLAN]`.
CommandCall run(const std::string& scenario, const std::string& out, const std::string& cache = "",
                const std::string& plan = "") {
  ocplab::apps::RunArgs a;
  a.scenario = scenario;
  a.out = out;
  if (!cache.empty()) a.plan_cache = cache;
  a.plan = plan;
  return call(ocplab::apps::run_run, a);
}

/// `ocplab plan SCENARIO --out OUT`.
CommandCall plan(const std::string& scenario, const std::string& out) {
  ocplab::apps::PlanArgs a;
  a.scenario = scenario;
  a.out = out;
  return call(ocplab::apps::run_plan, a);
}

CommandCall report(const std::string& dir) {
  ocplab::apps::ReportArgs a;
  a.dir = dir;
  return call(ocplab::apps::run_report, a);
}

/// A 4 s single-vehicle step of 0.2 m (fast to plan), with extra simulation and planner text.
std::string write_scenario(const std::string& name, const std::string& extra, const std::string& planner_options = "",
                           const std::string& controller_options = "") {
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  std::ofstream f(path);
  f << "name: " << name << "\nmodel: {family: freeflyer, configuration: single}\nhorizon: {knots: 41, dt: 0.1}\n"
    << "initial: {p: [0, 0, 5]}\ngoal: {p: [0, 0.2, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}\n"
    << "cost: {weights: {p: 10, v: 10, q: 400, w: 400, u: 100}}\n"
    << "bounds: {u: {lower: -4000, upper: 4000, unit: rpm}}\n"
    << "controller: {bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}"
    << (controller_options.empty() ? "" : ", options: {" + controller_options + "}") << "}\n"
    << "planner: {backend: ipopt, options: {" << planner_options << "}}\n"
    << extra;
  return path;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(RunCommand, WritesStepsSummaryAndTheResolvedScenario) {
  const std::string dir = ::testing::TempDir() + "/run_ok", cache = ::testing::TempDir() + "/run_cache";
  fs::remove_all(cache);
  const std::string path = write_scenario("tiny_run", "simulation: {delay: zero}\n");
  const CommandCall r = run(path, dir, cache);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_EQ(r.out.find("cached"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("run tiny_run -> " + dir + "\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\nsuccess: 40 steps, "), std::string::npos) << r.out;
  const nlohmann::json j = read_json(dir + "/summary.json");
  EXPECT_EQ(j["status"], "success");
  EXPECT_EQ(j["steps"], 40);
  for (const char* key : {"p_rms", "p_max", "v_rms", "att_rms", "att_max", "w_rms"}) {
    ASSERT_TRUE(j["tracking"].contains(key)) << key;
    EXPECT_LT(j["tracking"][key].get<double>(), 0.05) << key;
  }
  for (const char* key : {"mean", "p50", "p99", "max"}) EXPECT_EQ(j["feedback_delay_s"][key], 0.0) << key;
  EXPECT_TRUE(j["min_obstacle_clearance_m"].is_null());
  EXPECT_GT(j["energy"].get<double>(), 0.0);
  EXPECT_GT(j["wall_time_s"].get<double>(), 0.0);
  // The plant's integrator counters: every tick advanced it, at least one restart per command change.
  const nlohmann::json& plant = j["plant"];
  EXPECT_GE(plant["advances"].get<long>(), 40);
  EXPECT_GE(plant["restarts"].get<long>(), 1);
  EXPECT_GT(plant["steps"].get<long>(), plant["advances"].get<long>());
  EXPECT_GT(plant["rhs_evals"].get<long>(), plant["steps"].get<long>());
  EXPECT_EQ(plant["failures"], 0);
  const std::vector<std::string> steps = lines_of(dir + "/steps.csv");
  ASSERT_EQ(steps.size(), 41u);  // header + one row per tick
  EXPECT_EQ(steps[0].rfind("t,phase,controller,px,", 0), 0u) << steps[0];
  EXPECT_NE(steps[0].find(",rpm6,delay_s,feedback_s,preparation_s,kkt,objective,qp_iterations,"), std::string::npos);
  EXPECT_NE(steps[1].find(",cobot1,"), std::string::npos);
  EXPECT_NE(steps[1].find(",success,optimal"), std::string::npos) << steps[1];
  // run.yaml is a scenario: running it again takes the plan from the cache and flies the same (zero delay).
  const CommandCall again = run(dir + "/run.yaml", dir + "2", cache);
  ASSERT_EQ(again.exit_code, 0) << again.out << again.err;
  EXPECT_NE(again.out.find("cached success"), std::string::npos) << again.out;
  EXPECT_EQ(lines_of(dir + "2/steps.csv")[40].substr(0, 200), steps[40].substr(0, 200));
}

TEST(RunOutput, StepResponseHasTheOvershootAndSettlingOfTheLastStep) {
  // A synthetic set-point run: the reference jumps from (0,0,0) to (0,2,0) at t = 1 s; the
  // position rises linearly to 2.3 m at t = 3 s (15 % overshoot), then returns to 2.02 m at
  // t = 4 s and 2.0 m after (within the 2 % band of 4 cm from t = 3.93 s on).
  ocplab::control::ExperimentResult r;
  auto add = [&](double t, double y, double y_ref, int controller = 0) {
    ocplab::control::LoopRecord rec;
    rec.t = t;
    rec.controller = controller;
    rec.x = Eigen::VectorXd::Zero(13);
    rec.x_ref = Eigen::VectorXd::Zero(13);
    rec.x[1] = y;
    rec.x_ref[1] = y_ref;
    rec.e_p = std::abs(y - y_ref);
    r.records.push_back(rec);
  };
  for (int i = 0; i <= 60; ++i) {
    const double t = 0.1 * i;
    const double y = t <= 1.0 ? 0.0 : t <= 3.0 ? 1.15 * (t - 1.0) : t <= 4.0 ? 2.3 - 0.28 * (t - 3.0) : 2.0;
    add(t, y, t < 1.0 - 1e-9 ? 0.0 : 2.0);
    add(t, 99.0, 0.0, 1);  // another controller's records are ignored
  }
  const nlohmann::json j = ocplab::control::step_response_json(r);
  ASSERT_TRUE(j.is_object()) << j.dump();
  EXPECT_NEAR(j["t_step"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(j["step_m"].get<double>(), 2.0, 1e-12);
  EXPECT_NEAR(j["overshoot"].get<double>(), 0.15, 1e-12);
  // e_p = 0.3 - 0.28 (t - 3) <= 0.04 from t = 3.93 s: the first record inside to stay is t = 4.0 s.
  EXPECT_NEAR(j["settling_time_s"].get<double>(), 3.0, 1e-9);
  // Still outside the band at the end: no settling time.
  r.records.back().e_p = 1.0;
  for (auto& rec : r.records)
    if (rec.t > 5.95 && rec.controller == 0) rec.e_p = 1.0;
  EXPECT_TRUE(ocplab::control::step_response_json(r)["settling_time_s"].is_null());
  // No step at all.
  ocplab::control::ExperimentResult flat;
  for (int i = 0; i < 5; ++i) {
    ocplab::control::LoopRecord rec;
    rec.t = i;
    rec.x = rec.x_ref = Eigen::VectorXd::Zero(13);
    flat.records.push_back(rec);
  }
  EXPECT_TRUE(ocplab::control::step_response_json(flat).is_null());
}

TEST(RunCommand, AFailedRunWritesItsStatusAndNoCompleteLookingFiles) {
  const std::string dir = ::testing::TempDir() + "/run_fail", cache = ::testing::TempDir() + "/run_cache_fail";
  fs::remove_all(cache);
  // A successful run first, so that stale files exist.
  ASSERT_EQ(run(write_scenario("tiny_ok", ""), dir, cache).exit_code, 0);
  ASSERT_TRUE(fs::exists(dir + "/steps.csv"));
  const CommandCall r = run(write_scenario("tiny_fail", "", "max_iter: 2, hessian_approximation: exact"), dir, cache);
  EXPECT_EQ(r.exit_code, 1) << r.out << r.err;
  EXPECT_NE(r.out.find("message: plan of tiny_fail failed"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(dir + "/summary.json");
  EXPECT_EQ(j["status"], "max_iterations");
  EXPECT_NE(j["message"].get<std::string>().find("plan of tiny_fail failed"), std::string::npos);
  EXPECT_EQ(j["steps"], 0);
  EXPECT_FALSE(fs::exists(dir + "/steps.csv"));
  EXPECT_TRUE(fs::exists(dir + "/steps_partial.csv"));
  EXPECT_TRUE(fs::exists(dir + "/run.yaml"));
  for (const auto& entry : fs::directory_iterator(cache)) {
    EXPECT_EQ(entry.path().filename().string().rfind("tiny_ok-", 0), 0u) << entry.path();
  }
}

TEST(RunCommand, ControllerOptionsReachTheSolverAndBadOnesAreRejectedFirst) {
  const std::string dir = ::testing::TempDir() + "/run_ctl_opt", cache = ::testing::TempDir() + "/run_ctl_cache";
  fs::remove_all(dir);
  // Without the predicted active set every tick is an interior point solve; with it most are sweeps.
  const CommandCall off =
      run(write_scenario("ctl_off", "simulation: {delay: zero}\n", "", "predict_active_set: false"), dir, cache);
  ASSERT_EQ(off.exit_code, 0) << off.out << off.err;
  const nlohmann::json j = read_json(dir + "/summary.json");
  EXPECT_EQ(j["off_fast_path_steps"], j["steps"]);
  std::ifstream resolved(dir + "/run.yaml");
  const std::string yaml((std::istreambuf_iterator<char>(resolved)), std::istreambuf_iterator<char>());
  EXPECT_NE(yaml.find("predict_active_set: false"), std::string::npos) << "run.yaml keeps controller.options";
  const CommandCall on = run(write_scenario("ctl_on", "simulation: {delay: zero}\n"), dir + "_on", cache);
  ASSERT_EQ(on.exit_code, 0) << on.out << on.err;
  EXPECT_LT(read_json(dir + "_on/summary.json")["off_fast_path_steps"].get<int>(), 10);
  // Unknown keys, bad values and the keys that have their own controller fields: exit 2, nothing written.
  for (const auto& [options, field] : std::vector<std::pair<std::string, std::string>>{
           {"predict_active_sets: false", "controller.options.predict_active_sets"},
           {"qp_tol: -1", "controller.options.qp_tol"},
           {"qp_solver: condensed", "ctl_bad.yaml:8: controller.options.qp_solver"},  // the loader's, with the line
           {"feedback_deadline_s: 0.01", "ctl_bad.yaml:8: controller.options.feedback_deadline_s"}}) {
    fs::remove_all(dir + "_bad");
    const CommandCall bad = run(write_scenario("ctl_bad", "", "", options), dir + "_bad", cache);
    EXPECT_TRUE(IsBadInput(bad, field)) << options;
    EXPECT_FALSE(fs::exists(dir + "_bad")) << options;
  }
}

TEST(RunCommand, ALaterPhasesBadControllerOptionIsRejectedFirstWithItsFileNamed) {
  // formation_payload hands over to formation_transport at the grasp: a bad option
  // there is an error before the approach is planned or flown, naming that file.
  const fs::path dir = fs::path(::testing::TempDir()) / "phase_options";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path shipped = fs::path(OCPLAB_TEST_SOURCE_DIR) / "problems/freeflyer/scenarios";
  fs::copy_file(shipped / "formation_payload.yaml", dir / "formation_payload.yaml");
  std::ifstream in(shipped / "formation_transport.yaml");
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t at = text.find("\ncontroller:");
  ASSERT_NE(at, std::string::npos);
  text.insert(at + 12, "\n  options: {qp_tolerance: 1e-9}");
  std::ofstream(dir / "formation_transport.yaml") << text;
  const CommandCall r = run((dir / "formation_payload.yaml").string(), (dir / "out").string());
  EXPECT_TRUE(IsBadInput(r, (dir / "formation_transport.yaml").string() + ": controller.options.qp_tolerance"));
  EXPECT_FALSE(fs::exists(dir / "out"));
}

TEST(RunCommand, BadScenarioIsRejectedWithTheFieldNamed) {
  const std::string bad_dir = ::testing::TempDir() + "/run_bad";
  fs::remove_all(bad_dir);
  const CommandCall r = run(write_scenario("tiny_bad", "simulation: {delay: sometimes}\n"), bad_dir);
  EXPECT_TRUE(IsBadInput(r, "tiny_bad.yaml:10: simulation.delay"));
  EXPECT_NE(r.err.find("simulation.delay: unknown value 'sometimes'"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_FALSE(fs::exists(bad_dir));
  const CommandCall missing = run("no_such_scenario", bad_dir);
  EXPECT_TRUE(IsBadInput(missing, "scenario"));
  EXPECT_NE(missing.err.find("no file or shipped scenario 'no_such_scenario'"), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(bad_dir));
}

TEST(RunCommand, TracksAGivenPlanFileAndRejectsAMismatchedOne) {
  const std::string plan_dir = ::testing::TempDir() + "/given_plan";
  const std::string path = write_scenario("tiny_given", "simulation: {delay: zero}\n");
  ASSERT_EQ(plan(path, plan_dir).exit_code, 0);
  const std::string dir = ::testing::TempDir() + "/run_given";
  const CommandCall r = run(path, dir, "", plan_dir + "/plan.csv");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("\nplan tiny_given: " + plan_dir + "/plan.csv (41 knots)\n"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(dir + "/summary.json");
  EXPECT_EQ(j["plans"][0]["file"], plan_dir + "/plan.csv");
  EXPECT_LT(j["tracking"]["p_max"].get<double>(), 0.05);
  // A formation plan does not fit the single-vehicle model: bad input, nothing written.
  std::ofstream(plan_dir + "/wrong.csv") << "t,px\n0,0\n";
  const std::string bad_dir = ::testing::TempDir() + "/run_given_bad";
  fs::remove_all(bad_dir);
  const CommandCall bad = run(path, bad_dir, "", plan_dir + "/wrong.csv");
  EXPECT_TRUE(IsBadInput(bad, plan_dir + "/wrong.csv:1"));
  EXPECT_FALSE(fs::exists(bad_dir));
}

bool is_png(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  return in && std::string(sig + 1, 3) == "PNG" && fs::file_size(path) > 5000;
}

TEST(ReportCommand, RunAndPlanDirectoriesGetEveryFigure) {
  const std::string dir = ::testing::TempDir() + "/report_run", plan_dir = ::testing::TempDir() + "/report_plan";
  const std::string path = write_scenario("tiny_report", "simulation: {delay: measured}\n");
  ASSERT_EQ(run(path, dir, ::testing::TempDir() + "/report_cache").exit_code, 0);
  const CommandCall r = report(dir);
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  std::ifstream in(dir + "/report/index.html");
  std::stringstream page;
  page << in.rdbuf();
  for (const char* stem : {"tracking_errors", "states", "solver", "feedback_delay", "controls", "trajectory_3d",
                           "predictions"}) {
    SCOPED_TRACE(stem);
    EXPECT_NE(page.str().find(std::string("src=\"") + stem + ".png\""), std::string::npos);
    EXPECT_TRUE(is_png(dir + "/report/" + stem + ".png"));
    EXPECT_GT(fs::file_size(dir + "/report/" + stem + ".pdf"), 1000u);
  }
  EXPECT_NE(page.str().find("feedback_delay_s.mean"), std::string::npos);
  ASSERT_EQ(plan(path, plan_dir).exit_code, 0);
  ASSERT_EQ(report(plan_dir).exit_code, 0);
  EXPECT_TRUE(is_png(plan_dir + "/report/plan_states.png"));
  EXPECT_TRUE(is_png(plan_dir + "/report/plan_controls.png"));
}

TEST(ReportCommand, FailsClearlyWithoutMatplotlibOrWithAWrongDirectory) {
  const CommandCall none = report(::testing::TempDir());
  EXPECT_EQ(none.exit_code, 2) << none.out << none.err;
  EXPECT_NE(none.err.find("not a run (steps.csv), plan (plan.csv), sweep (sweep.csv) or compare (compare.json) "
                          "directory"),
            std::string::npos)
      << none.err;
  // OCPLAB_PYTHON for this call only.
  const char* was = std::getenv("OCPLAB_PYTHON");
  const std::optional<std::string> saved = was ? std::optional<std::string>(was) : std::nullopt;
  ::setenv("OCPLAB_PYTHON", "/nonexistent/python", 1);
  const CommandCall nopy = report(::testing::TempDir());
  if (saved) {
    ::setenv("OCPLAB_PYTHON", saved->c_str(), 1);
  } else {
    ::unsetenv("OCPLAB_PYTHON");
  }
  EXPECT_EQ(nopy.exit_code, 1);
  EXPECT_EQ(nopy.err.rfind("ocplab: error: report needs Python 3 with matplotlib", 0), 0u) << nopy.err;
  EXPECT_NE(nopy.err.find("tried: /nonexistent/python\n"), std::string::npos) << nopy.err;
}

TEST(PlanCache, KeyFollowsEveryPlanningInputButNotTheController) {
  using ocplab::problems::Scenario;
  const Scenario base = ocplab::problems::load_scenario(write_scenario("key_base", ""));
  const std::string key = ocplab::control::plan_key(base);
  EXPECT_EQ(key.size(), 16u);
  Scenario other = base;
  other.controller.W_p = 99.0;
  other.simulation.delay = Scenario::Simulation::Delay::zero;
  EXPECT_EQ(ocplab::control::plan_key(other), key);
  for (int change = 0; change < 5; ++change) {
    Scenario s = base;
    switch (change) {
      case 0: s.initial_state[0] += 1e-9; break;
      case 1: s.cost.stage[0].weight += 1.0; break;
      case 2: s.bounds.input_upper[0] *= 0.5; break;
      case 3: s.planner.options.emplace_back("tol", "1e-9"); break;
      case 4: s.dt = 0.05; break;
    }
    EXPECT_NE(ocplab::control::plan_key(s), key) << change;
  }
}

TEST(PlanCache, PlanCsvReadsBackAndBadFilesNameTheLine) {
  const std::string dir = ::testing::TempDir() + "/plan_read";
  ASSERT_EQ(plan(write_scenario("tiny_plan", ""), dir).exit_code, 0);
  const ocplab::problems::Scenario s = ocplab::problems::load_scenario(::testing::TempDir() + "/tiny_plan.yaml");
  const ocplab::core::Trajectory t = ocplab::control::read_plan_csv(dir + "/plan.csv", *s.model.model);
  EXPECT_EQ(t.x.cols(), 41);
  EXPECT_EQ(t.u.cols(), 40);
  EXPECT_NEAR(t.x(1, 40), 0.2, 1e-6);  // the goal
  EXPECT_EQ(t.t.back(), 4.0);
  // A damaged row.
  std::vector<std::string> lines = lines_of(dir + "/plan.csv");
  lines[3] = lines[3].substr(0, lines[3].size() / 2) + ",x";
  std::ofstream(dir + "/bad.csv") << [&] {
    std::string all;
    for (const std::string& l : lines) all += l + "\n";
    return all;
  }();
  try {
    (void)ocplab::control::read_plan_csv(dir + "/bad.csv", *s.model.model);
    FAIL();
  } catch (const ocplab::core::ValidationError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:4"), std::string::npos) << e.what();
  }
}

}  // namespace

namespace dump_qp_test {

/// The tiny step with a far obstacle made soft in the NMPC: its QPs carry soft rows.
std::string write_soft_scenario(const std::string& name, const std::string& qp_solver = "structured") {
  const std::string path = ::testing::TempDir() + "/" + name + ".yaml";
  std::ofstream f(path);
  f << "name: " << name << "\nmodel: {family: freeflyer, configuration: single, clearance_radius: 0.5}\n"
    << "horizon: {knots: 41, dt: 0.1}\ninitial: {p: [0, 0, 5]}\n"
    << "goal: {p: [0, 0.2, 5], v: [0, 0, 0], q: [1, 0, 0, 0], w: [0, 0, 0]}\n"
    << "cost: {weights: {p: 10, v: 10, q: 400, w: 400, u: 100}}\n"
    << "bounds: {u: {lower: -4000, upper: 4000, unit: rpm}}\n"
    << "obstacles: [{center: [0, 4, 5], radius: 0.3}]\n"
    << "controller: {bounds: {u: {lower: -10000, upper: 10000, unit: rpm}}, soft: {obstacles: {}}, qp_solver: "
    << qp_solver << "}\n"
    << "planner: {backend: ipopt}\nsimulation: {delay: zero, duration: 2}\n";
  return path;
}

CommandCall run_dump(const std::string& scenario, const std::string& out, const std::string& cache,
                     const std::string& dump) {
  ocplab::apps::RunArgs a;
  a.scenario = scenario;
  a.out = out;
  a.plan_cache = cache;
  a.dump_qp = dump;
  return call(ocplab::apps::run_run, a);
}

/// Column `name` of steps.csv, row by row.
std::vector<std::string> column(const std::string& dir, const std::string& name) {
  const std::vector<std::string> lines = lines_of(dir + "/steps.csv");
  std::vector<std::string> header;
  std::stringstream h(lines.at(0));
  for (std::string c; std::getline(h, c, ',');) header.push_back(c);
  const auto at = static_cast<std::size_t>(std::find(header.begin(), header.end(), name) - header.begin());
  std::vector<std::string> out;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    std::stringstream row(lines[i]);
    std::vector<std::string> cells;
    for (std::string c; std::getline(row, c, ',');) cells.push_back(c);
    out.push_back(cells.at(at));
  }
  return out;
}

TEST(RunCommand, DumpQpWritesTheStepsQpsForReplay) {
  const std::string scenario = write_soft_scenario("tiny_soft");
  const std::string cache = ::testing::TempDir() + "/dump_cache";
  const std::string dir = ::testing::TempDir() + "/dump_rows";
  const CommandCall r = run_dump(scenario, dir, cache, "0,5");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("wrote 2 QPs as"), std::string::npos) << r.out;
  const std::vector<std::string> objective = column(dir, "objective");
  for (const int row : {0, 5}) {
    const std::string file = dir + "/qp_" + std::to_string(row) + ".json";
    ASSERT_TRUE(fs::exists(file)) << file;
    const ocplab::qp::OcpQp qp = ocplab::qp::read_qp_json(file);
    ASSERT_FALSE(qp.dims.ns.empty()) << "the soft obstacle's rows are in the dump";
    ocplab::qp::StructuredIpm ipm;
    ipm.setup(qp.dims);
    ocplab::qp::OcpQpSolution sol(qp.dims);
    const ocplab::qp::QpStats st = ipm.solve(qp, sol);
    ASSERT_EQ(st.status, ocplab::core::StatusCode::success) << st.message;
    // The replayed QP has the optimum the step reported.
    const double want = std::stod(objective.at(static_cast<std::size_t>(row)));
    EXPECT_NEAR(st.objective, want, 1e-6 * (1.0 + std::abs(want))) << "row " << row;
  }
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) files += e.path().filename().string().starts_with("qp_");
  EXPECT_EQ(files, 2u);
  // "fallback": one file per step off the fast path, and an earlier run's dumps are gone.
  // (With the condensed solver there is no fast path: every step is dumped.)
  const CommandCall f = run_dump(write_soft_scenario("tiny_soft_condensed", "condensed"), dir, cache, "fallback");
  ASSERT_EQ(f.exit_code, 0) << f.err;
  const std::vector<std::string> fast = column(dir, "fast_path");
  std::size_t off = 0;
  for (std::size_t i = 0; i < fast.size(); ++i) {
    const bool dumped = fs::exists(dir + "/qp_" + std::to_string(i) + ".json");
    EXPECT_EQ(dumped, fast[i] == "0") << "row " << i;
    off += fast[i] == "0";
  }
  EXPECT_EQ(off, fast.size());
  // A bad list is named before anything is written.
  const std::string bad = ::testing::TempDir() + "/dump_bad";
  EXPECT_TRUE(IsBadInput(run_dump(scenario, bad, cache, "1,x"), "--dump-qp"));
  EXPECT_FALSE(fs::exists(bad));
}

}  // namespace dump_qp_test
