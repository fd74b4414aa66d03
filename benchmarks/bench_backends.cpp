// Every OCP backend on one NMPC-sized problem: the step scenario's controller
// OCP (N intervals of ts = 0.1 s, the Sec. 6.3.2 weights, ±10000 rpm), a 1 m
// set point along y, solved from the initial state held.  What a controller
// scheme other than the RTI pays per tick when it solves the OCP to
// convergence (docs/benchmarks.md, "Backends on the NMPC problem").
#include <benchmark/benchmark.h>

#include "backends/solver.hpp"
#include "problems/scenario.hpp"

namespace {

void backend_nmpc(benchmark::State& state, const std::string& backend, const std::string& transcription) {
  ocplab::problems::Scenario s = ocplab::problems::load_scenario(ocplab::problems::resolve_scenario("step"));
  s.controller.N = static_cast<int>(state.range(0));
  ocplab::core::Ocp ocp = ocplab::problems::build_nmpc_ocp(s);
  Eigen::VectorXd ref = s.initial_state;
  ref[1] += 1.0;
  ocp.set_state_reference(ref);
  const ocplab::core::Trajectory guess{
      {}, s.initial_state.replicate(1, ocp.horizon() + 1), Eigen::MatrixXd::Zero(ocp.nu(), ocp.horizon())};
  auto solver = ocplab::backends::make_solver(backend, {.transcription = transcription});
  int iterations = 0;
  double cost = 0.0;
  for (auto _ : state) {
    const auto r = solver->solve(ocp, guess);
    if (!r.summary.status.ok()) state.SkipWithError(r.summary.brief_report().c_str());
    iterations = r.summary.iterations;
    cost = r.summary.cost;
  }
  state.counters["iterations"] = iterations;
  state.counters["cost"] = cost;
}

}  // namespace

#define OCPLAB_BACKEND_BENCH(name, backend, transcription)                                      \
  BENCHMARK_CAPTURE(backend_nmpc, name, std::string(backend), std::string(transcription)) \
      ->ArgName("N")                                                                         \
      ->Arg(10)                                                                              \
      ->Arg(20)                                                                              \
      ->Arg(40)                                                                              \
      ->Unit(benchmark::kMillisecond)                                                        \
      ->MinTime(0.5)

OCPLAB_BACKEND_BENCH(rti_sqp, "rti", "");
OCPLAB_BACKEND_BENCH(ipopt_ms, "ipopt", "multiple_shooting");
OCPLAB_BACKEND_BENCH(ipopt_ss, "ipopt", "single_shooting");
OCPLAB_BACKEND_BENCH(altro, "altro", "");
OCPLAB_BACKEND_BENCH(slsqp_ss, "nlopt-slsqp", "single_shooting");
OCPLAB_BACKEND_BENCH(slsqp_ms, "nlopt-slsqp", "multiple_shooting");
BENCHMARK_MAIN();
