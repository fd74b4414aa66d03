// core::interruption_point stops ALTRO, Ipopt, the closed loop and the process pool with
// core::Interrupted (and nothing turns it into a status); the step table that steps.csv
// and the Python module share; scenario overrides on a scenario held in memory.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <sstream>

#include "backends/solver.hpp"
#include "control/experiment.hpp"
#include "control/process_pool.hpp"
#include "control/run_output.hpp"
#include "control/sweep.hpp"
#include "core/interrupt.hpp"
#include "core/validation.hpp"
#include "problems/scenario.hpp"

namespace ocplab::control {
namespace {

using problems::Scenario;

// A check that interrupts at its n-th call (and counts the calls).
int g_calls = 0;
int g_interrupt_at = 0;
void counting_check() {
  if (++g_calls == g_interrupt_at) throw core::Interrupted{};
}

struct CheckInstalled {
  explicit CheckInstalled(int interrupt_at) {
    g_calls = 0;
    g_interrupt_at = interrupt_at;
    previous = core::set_interrupt_check(&counting_check);
  }
  ~CheckInstalled() { core::set_interrupt_check(previous); }
  core::InterruptCheck previous;
};

Scenario small_step() {
  Scenario s = problems::load_scenario(problems::resolve_scenario("step"));
  return apply_overrides(s, {{"horizon.knots", "51"}, {"horizon.dt", "2.0"}, {"simulation.duration", "5"}});
}

TEST(Interruption, NoCheckInstalledIsANoOp) {
  ASSERT_EQ(core::set_interrupt_check(nullptr), nullptr);
  EXPECT_NO_THROW(core::interruption_point());
}

TEST(Interruption, StopsAltroAndIpoptAtTheRequestedIteration) {
  const Scenario s = small_step();
  const core::Ocp ocp = problems::build_planning_ocp(s);
  for (const char* id : {"altro", "ipopt"}) {
    SCOPED_TRACE(id);
    // Uninterrupted, the solve takes more than three iterations.
    const backends::OcpResult whole = backends::make_solver(id)->solve(ocp, problems::initial_guess(s, ocp));
    ASSERT_TRUE(whole.summary.status.ok()) << whole.summary.status.message;
    ASSERT_GT(whole.summary.iterations, 3);
    CheckInstalled check(3);
    EXPECT_THROW((void)backends::make_solver(id)->solve(ocp, problems::initial_guess(s, ocp)), core::Interrupted);
    EXPECT_EQ(g_calls, 3);  // it stopped at the third point, not later
  }
  // Ipopt's process-wide lock was released: the next solve runs.
  EXPECT_TRUE(backends::make_solver("ipopt")->solve(ocp, problems::initial_guess(s, ocp)).summary.status.ok());
}

TEST(Interruption, StopsTheClosedLoopAtATick) {
  const Scenario s = small_step();
  const PlanProvider planner = [](const Scenario& sc) {
    const core::Ocp ocp = problems::build_planning_ocp(sc);
    return backends::make_solver("altro")->solve(ocp, problems::initial_guess(sc, ocp));
  };
  const backends::OcpResult plan = planner(s);
  ASSERT_TRUE(plan.summary.status.ok());
  const PlanProvider cached = [&](const Scenario&) { return plan; };
  const ExperimentResult whole = run_experiment(s, cached);
  ASSERT_TRUE(whole.status.ok()) << whole.status.message;
  ASSERT_GT(whole.records.size(), 20u);
  CheckInstalled check(20);
  EXPECT_THROW((void)run_experiment(s, cached), core::Interrupted);
  EXPECT_EQ(g_calls, 20);
}

TEST(Interruption, TheProcessPoolKillsAndReapsItsChildren) {
  CheckInstalled check(2);  // the second finished item interrupts
  int done = 0;
  EXPECT_THROW(run_forked(
                   6, 3,
                   [](int i) {
                     if (i >= 2) ::sleep(30);  // the items still running when the parent stops
                     return std::string("ok");
                   },
                   [&](const ChildResult&) { ++done; }),
               core::Interrupted);
  EXPECT_EQ(done, 2);
  // No child is left: not running, not a zombie.
  EXPECT_EQ(::waitpid(-1, nullptr, WNOHANG), -1);
  EXPECT_EQ(errno, ECHILD);
}

TEST(StepTable, ColumnsMatchStepsCsvAtFullPrecision) {
  const Scenario s = small_step();
  const core::Ocp ocp = problems::build_planning_ocp(s);
  const backends::OcpResult plan = backends::make_solver("altro")->solve(ocp, problems::initial_guess(s, ocp));
  const ExperimentResult r = run_experiment(s, [&](const Scenario&) { return plan; });
  ASSERT_TRUE(r.status.ok());
  const StepTable table = steps_table(s, r);
  ASSERT_EQ(table.rows, r.records.size());
  std::istringstream csv(steps_csv(s, r));
  std::string header;
  std::getline(csv, header);
  std::string expected;
  for (const StepTable::Column& c : table.columns) {
    expected += (expected.empty() ? "" : ",") + c.name;
    if (c.kind == StepTable::Kind::text) {
      ASSERT_EQ(c.texts.size(), table.rows) << c.name;
    } else {
      ASSERT_EQ(c.values.size(), table.rows) << c.name;
    }
  }
  EXPECT_EQ(header, expected);
  // Full precision: the table's state column is the record's value exactly.
  const auto px = std::find_if(table.columns.begin(), table.columns.end(), [](const auto& c) { return c.name == "px"; });
  ASSERT_NE(px, table.columns.end());
  for (std::size_t k = 0; k < table.rows; ++k) EXPECT_EQ(px->values[k], r.records[k].x[0]);
  // Each CSV row has one cell per column.
  std::string line;
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_EQ(static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1, table.columns.size());
  }
  EXPECT_EQ(rows, table.rows);
}

TEST(Overrides, ApplyToAScenarioHeldInMemory) {
  // A scenario from text (no file): the overrides edit its text, and the result's text
  // carries them (a second override keeps the first).
  const Scenario base = problems::load_scenario(problems::resolve_scenario("step"));
  const Scenario text = problems::load_scenario_from_string(base.source_yaml, "in_memory");
  ASSERT_TRUE(text.file.empty());
  const Scenario a = apply_overrides(text, {{"controller.N", "33"}}, "");
  const Scenario b = apply_overrides(a, {{"controller.ts", "0.05"}}, "");
  EXPECT_EQ(b.controller.N, 33);
  EXPECT_DOUBLE_EQ(b.controller.ts, 0.05);
  try {
    (void)apply_overrides(b, {{"controller.N", "-1"}}, "");
    FAIL() << "a negative horizon was accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "controller.N");
  }
  try {
    (void)apply_overrides(b, {{"controller.N.", "3"}});
    FAIL() << "a path ending in a dot was accepted";
  } catch (const core::ValidationError& e) {
    EXPECT_EQ(e.field(), "--set controller.N.");
  }
  Scenario built;  // built in code: no text to edit
  EXPECT_THROW((void)apply_overrides(built, {{"controller.N", "3"}}), core::ValidationError);
}

}  // namespace
}  // namespace ocplab::control
