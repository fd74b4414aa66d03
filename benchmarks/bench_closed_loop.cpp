// A whole closed-loop experiment: 100 s of the thesis's experiments (1000 ticks
// of 0.1 s) with the NMPC on the CVODE plant, feedback delay measured, planning
// excluded (the plan comes from the plan cache, solved once when missing).  The
// target (DESIGN.md, issue 6) is <= 1 s of wall time per 100 s experiment.
#include <benchmark/benchmark.h>

#include <map>

#include "control/plan_cache.hpp"
#include "problems/scenario.hpp"
#include "control/experiment.hpp"
#include "control/flight.hpp"
#include "control/mpc_controller.hpp"

namespace {

using ocplab::problems::Scenario;

void experiment(benchmark::State& state, const std::string& name) {
  const Scenario scenario = ocplab::problems::load_scenario(ocplab::problems::resolve_scenario(name));
  ocplab::control::PlanCacheOptions cache;
  cache.directory = std::string(OCPLAB_SOURCE_DIR) + "/results/.plan_cache";
  std::map<std::string, ocplab::backends::OcpResult> plans;  // solved (or read) once, outside the timing
  const ocplab::control::PlanProvider planner = [&](const Scenario& s) {
    auto it = plans.find(s.name);
    if (it == plans.end()) it = plans.emplace(s.name, ocplab::control::cached_plan(s, cache)).first;
    return it->second;
  };
  double simulated = 0.0;
  for (auto _ : state) {
    const ocplab::control::ExperimentResult r = ocplab::control::run_experiment(scenario, planner);
    if (!r.status.ok()) {
      state.SkipWithError(r.status.message.c_str());
      break;
    }
    state.SetIterationTime(r.wall_time_s);
    simulated = r.records.empty() ? 0.0 : r.records.back().t + scenario.controller.ts;
    state.counters["feedback_mean_us"] = 1e6 * r.summary.feedback.mean;
  }
  state.counters["simulated_s"] = simulated;
}

/// One feedback of a baseline controller (docs/energy.md's compute per tick): the
/// single Space CoBot's OCP of `step`, a set point 10 cm and 0.1 rad away.
void baseline_feedback(benchmark::State& state, const std::string& scheme) {
  const Scenario scenario = ocplab::problems::load_scenario(ocplab::problems::resolve_scenario("step"));
  ocplab::control::MpcOptions options = ocplab::control::mpc_options(scenario);
  ocplab::control::set_scheme(options, scheme);
  ocplab::control::MpcController mpc(ocplab::problems::build_nmpc_ocp(scenario), options);
  Eigen::VectorXd x = scenario.initial_state, x_ref = scenario.initial_state;
  x_ref[1] += 0.1;
  x[7] = 0.05;  // a 0.1 rad roll (normalized below)
  x.segment<4>(6).normalize();
  mpc.set_setpoint(x_ref);
  mpc.initialize(x);
  mpc.prepare(0.0);
  Eigen::VectorXd u(mpc.nu());
  for (auto _ : state) {
    mpc.feedback(0.0, x, u);
    benchmark::DoNotOptimize(u.data());
  }
}

}  // namespace

BENCHMARK_CAPTURE(baseline_feedback, pid, std::string("pid"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(baseline_feedback, geometric, std::string("geometric"))->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(baseline_feedback, lqr, std::string("lqr"))->Unit(benchmark::kMicrosecond);

BENCHMARK_CAPTURE(experiment, step, std::string("step"))->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(experiment, obstacle, std::string("obstacle"))
    ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(experiment, unmodelled_payload, std::string("unmodelled_payload"))
    ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(experiment, formation_approach, std::string("formation_approach"))
    ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(experiment, formation_transport, std::string("formation_transport"))
    ->UseManualTime()->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_MAIN();
