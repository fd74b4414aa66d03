// ALTRO on the eight shipped thesis scenarios at their full 1001 knots
// (Table 6.1 plus the formation phases), from the scenario's deterministic
// guess with the backend's default options.  Each iteration is one complete solve.
#include <benchmark/benchmark.h>

#include "backends/solver.hpp"
#include "problems/scenario.hpp"

namespace {

void altro_plan(benchmark::State& state, const std::string& scenario_name) {
  const ocplab::problems::Scenario s =
      ocplab::problems::load_scenario(ocplab::problems::resolve_scenario(scenario_name));
  const ocplab::core::Ocp ocp = ocplab::problems::build_planning_ocp(s);
  const ocplab::core::Trajectory guess = ocplab::problems::initial_guess(s, ocp);
  auto solver = ocplab::backends::make_solver("altro");
  ocplab::backends::OcpResult r;
  for (auto _ : state) {
    r = solver->solve(ocp, guess);
    if (!r.summary.status.ok()) state.SkipWithError(r.summary.brief_report().c_str());
  }
  state.counters["ilqr_iterations"] = r.summary.iterations;
  state.counters["al_iterations"] = r.summary.outer_iterations;
  state.counters["projection_steps"] = r.summary.projection_iterations;
  state.counters["c_max"] = r.summary.c_max;
  state.counters["cost"] = r.summary.cost;
}

}  // namespace

BENCHMARK_CAPTURE(altro_plan, step_unconstrained, std::string("step_unconstrained"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, step, std::string("step"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, step_payload, std::string("step_payload"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, obstacle, std::string("obstacle"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, obstacle_payload, std::string("obstacle_payload"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, two_obstacles, std::string("two_obstacles"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, formation_approach, std::string("formation_approach"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(altro_plan, formation_transport, std::string("formation_transport"))->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
