// Ipopt on the thesis's step and one-obstacle problems, both transcriptions, at
// the full 1001 knots (Table 6.2) and a short 401-knot variant (same problem
// over 40 s).  Each iteration is one complete solve from the scenario's guess.
#include <benchmark/benchmark.h>

#include "backends/solver.hpp"
#include "problems/scenario.hpp"

namespace {

void ipopt_plan(benchmark::State& state, const std::string& scenario_name, const std::string& transcription) {
  ocplab::problems::Scenario s =
      ocplab::problems::load_scenario(ocplab::problems::resolve_scenario(scenario_name));
  s.knots = static_cast<int>(state.range(0));
  const ocplab::core::Ocp ocp = ocplab::problems::build_planning_ocp(s);
  const ocplab::core::Trajectory guess = ocplab::problems::initial_guess(s, ocp);
  auto solver = ocplab::backends::make_solver("ipopt", {.transcription = transcription});
  int iterations = 0;
  for (auto _ : state) {
    const auto r = solver->solve(ocp, guess);
    if (!r.summary.status.ok()) state.SkipWithError(r.summary.brief_report().c_str());
    iterations = r.summary.iterations;
  }
  state.counters["ipopt_iterations"] = iterations;
}

}  // namespace

BENCHMARK_CAPTURE(ipopt_plan, step_ms, std::string("step"), std::string("multiple_shooting"))
    ->ArgName("knots")->Arg(401)->Arg(1001)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(ipopt_plan, step_collocation, std::string("step"), std::string("collocation"))
    ->ArgName("knots")->Arg(401)->Arg(1001)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(ipopt_plan, obstacle_ms, std::string("obstacle"), std::string("multiple_shooting"))
    ->ArgName("knots")->Arg(401)->Arg(1001)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_CAPTURE(ipopt_plan, obstacle_collocation, std::string("obstacle"), std::string("collocation"))
    ->ArgName("knots")->Arg(401)->Arg(1001)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK_MAIN();
